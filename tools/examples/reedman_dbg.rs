// Temporary development harness (deleted before hand-off).
use hw_driver::{sensor_frame, CommandGuard, Decision, Hardware};
use ipc_types::CommandFrame;
use plant_emulator::dual_worm::DualWormEmulator;
fn main() {
    let mut s = scenarios::Scenario::builtin("reedman-pointer").unwrap();
    for a in std::env::args().skip(4) { let (k, v) = a.split_once('=').unwrap(); let f: f64 = v.parse().unwrap(); let c = s.controller.reedman.as_mut().unwrap(); match k { "kp" => { c.alpha.kp = [f;2]; c.beta.kp = [f;2]; } "kv" => { c.alpha.kv = [f;2]; c.beta.kv = [f;2]; } "ki" => { c.alpha.ki = [f;2]; c.beta.ki = [f;2]; } "follow" => c.follow_torque = f, "md" => s.plant.dual_worm.as_mut().unwrap().mesh_damping = f, "seed" => s.plant.dual_worm.as_mut().unwrap().sensors.seed = f as u64, "rigid" => s.plant.dual_worm.as_mut().unwrap().link_compliance = false, _ => panic!() } }
    let t0: f64 = std::env::args().nth(3).map(|a| a.parse().unwrap()).unwrap_or(0.0);
    let args: Vec<String> = std::env::args().collect();
    let t_end: f64 = args.get(1).map(|a| a.parse().unwrap()).unwrap_or(3.0);
    let every: usize = args.get(2).map(|a| a.parse().unwrap()).unwrap_or(50);
    let mut cycle = controller::runtime::check_scenario(&s, "x").unwrap();
    let mut hw = DualWormEmulator::from_scenario(&s).unwrap();
    let mut guard = CommandGuard::new(10_000_000, 3);
    let mut ev = armloop_rt::EventLog::with_capacity(1000);
    let mut pev = armloop_rt::EventLog::with_capacity(1000);
    let mut pending: Option<CommandFrame> = None;
    hw.safe_stop();
    let n = (t_end * 1000.0) as u64;
    for k in 0..n {
        let tick = 1_000_000_000 + k * 1_000_000;
        let r = hw.read(tick).unwrap();
        let mut f = sensor_frame(&r, guard.state(), 0);
        f.header.sequence = k + 1; f.header.sample_time_ns = tick; f.header.publish_time_ns = tick;
        if let Some(c) = pending.take() { guard.on_command(&c, tick, &mut pev); }
        match guard.decide(tick, &mut pev) { Decision::Apply(a) => hw.write(&a, tick).unwrap(), Decision::Brake => hw.safe_stop() }
        cycle.observe_sequence(k + 1);
        let out = cycle.step(k as f64 * 1e-3, tick + 250_000, Some(&f), &mut ev);
        let mut c = CommandFrame::zeroed(); c.header.sequence = k + 1; c.flags = out.flags; c.mode = out.mode as u32; c.motor = out.motor; c.pointer = out.pointer; c.header.sample_time_ns = tick;
        pending = Some(c);
        if k as usize % every == 0 && k as f64 * 1e-3 >= t0 {
            let a = hw.arm();
            for j in 0..2 {
                let jt = a.joint(j);
                println!("t {:.3} j{} th {:.6e} qref {:.6e} rate {:.3e} mesh [{:.2},{:.2}] wa {:.3} wb {:.3} cmd [{:.3},{:.3}] dq_est {:.4} tau {:.2}", k as f64*1e-3, j, jt.theta, out.q_ref[j], jt.rate, jt.mesh_torques()[0], jt.mesh_torques()[1], jt.worm_state(0).rate, jt.worm_state(1).rate, out.motor[2*j], out.motor[2*j+1], out.dq[j], a.truth().tau_act[j]);
            }
        }
    }
}
