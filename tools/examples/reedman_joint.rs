// Temporary development harness (deleted before hand-off).
use controller::laws::reedman::{JointDemand, JointMeasurement, UnwindingLaw, UnwindingSettings, WormJointModel};
use plant_emulator::dual_worm::joint::WormJoint;
use plant_emulator::dual_worm::mesh::Mesh;
fn main() {
    let s = scenarios::Scenario::builtin("reedman-pointer").unwrap();
    let p = s.plant.dual_worm.clone().unwrap();
    let c = s.controller.reedman.clone().unwrap();
    let args: Vec<String> = std::env::args().collect();
    let quant = args.get(1).map(|a| a == "q").unwrap_or(false);
    let w: f64 = args.get(2).map(|a| a.parse().unwrap()).unwrap_or(10.0);
    let follow: f64 = args.get(3).map(|a| a.parse().unwrap()).unwrap_or(0.1);
    let g = scenarios::UnwindingGains { kp: [3.0*w*w; 2], kv: [3.0*w; 2], ki: [w*w*w; 2] };
    let md: f64 = args.get(5).map(|a| a.parse().unwrap()).unwrap_or(p.mesh_damping);
    let mesh = Mesh { stiffness: p.mesh_stiffness, damping: md, half_gap: 0.5 * p.backlash_deg.to_radians() };
    let mut j = WormJoint::dual(&p.joint, mesh, &p.motor, 0.0);
    let _amax: f64 = args.get(4).map(|a| a.parse().unwrap()).unwrap_or(0.25);
    let mut law = UnwindingLaw::new(WormJointModel::new(&c.model), g.clone(), g, UnwindingSettings { follow_torque: follow, follow_ramp_s: 0.2, max_torque: 2.0, single_worm: false });
    let res = std::f64::consts::TAU / 20000.0;
    let (mut est, mut lastq) = (0.0, 0.0);
    let v_ref = 0.016; let tau_max = 6.0;
    let mut maxe: f64 = 0.0;
    for k in 0..20000 {
        let t = k as f64 * 1e-3;
        let tau_user = tau_max * (t / 0.8).min(1.0);
        let t = t - 1.0 + 1.0;
        let (qd, dqd, ddqd) = if t < 1.0 { (0.0, 0.0, 0.0) } else if t < 2.0 { let tt = t - 1.0; (0.5*v_ref*tt*tt, v_ref*tt, v_ref) } else { (0.5*v_ref + v_ref*(t-2.0), v_ref, 0.0) };
        let q = if quant { (j.theta / res).round() * res } else { j.theta };
        let raw = (q - lastq) / 1e-3; lastq = q;
        let cut: f64 = args.get(6).map(|a| a.parse().unwrap()).unwrap_or(3.0);
        let alpha = 1.0 - (-std::f64::consts::TAU * cut * 1e-3f64).exp();
        est += alpha * (raw - est);
        let dq = if quant { est } else { j.rate };
        let m = JointMeasurement { q, dq, tau_act: tau_user, motor: [1.5 * j.motor_current(0), 1.5 * j.motor_current(1)] };
        let d = JointDemand { q: qd, dq: dqd, ddq: ddqd, moving: t >= 1.0 };
        let cmd = law.joint(0, 1.0, &d, &m, 1e-3);
        j.set_motor_torque(0, cmd.motor[0]); j.set_motor_torque(1, cmd.motor[1]);
        for _ in 0..50 { j.step(tau_user, 2e-5); }
        let e = qd - j.theta;
        if t > 1.0 { maxe = maxe.max(e.abs()); }
        if k % 20 == 0 && t > 0.9 && t < 2.5 { println!("t {:.2} e {:.3e} rate {:.4} cmd {:.3?} mesh {:.2?} wa {:.3} wb {:.3}", t, e, j.rate, cmd.motor, j.mesh_torques(), j.worm_state(0).rate, j.worm_state(1).rate); }
    }
    println!("max |e| after start {:.3e} rad", maxe);
}
