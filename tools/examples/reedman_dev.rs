// Temporary development harness (deleted before hand-off).
fn main() {
    let mut s = scenarios::Scenario::builtin("reedman-pointer").unwrap();
    let mut verbose = 0usize;
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').unwrap();
        let f: f64 = v.parse().unwrap_or(0.0);
        let c = s.controller.reedman.as_mut().unwrap();
        match k {
            "dur" => s.timing.duration_s = Some(f),
            "follow" => c.follow_torque = f,
            "w" => { for g in [&mut c.alpha, &mut c.beta] { g.kp = [3.0*f*f; 2]; g.kv = [3.0*f; 2]; g.ki = [f*f*f; 2]; } }
            "cut" => s.controller.velocity = scenarios::VelocityEstimatorConfig::FilteredDifference { cutoff_hz: f },
            "obs" => s.controller.velocity = scenarios::VelocityEstimatorConfig::Observer { bandwidth_hz: f },
            "acc" => c.path_accel = f,
            "rigid" => s.plant.dual_worm.as_mut().unwrap().link_compliance = f == 0.0,
            "push" => s.plant.operator.as_mut().unwrap().push = if v == "tangent" { scenarios::PushRule::Tangent } else { scenarios::PushRule::Pointer },
            "single" => { s.plant.model = scenarios::PlantModel::SingleWormArm; c.single_worm = true; }
            "kp" => { c.alpha.kp = [f; 2]; c.beta.kp = [f; 2]; }
            "kv" => { c.alpha.kv = [f; 2]; c.beta.kv = [f; 2]; }
            "ki" => { c.alpha.ki = [f; 2]; c.beta.ki = [f; 2]; }
            "mk" => s.plant.dual_worm.as_mut().unwrap().mesh_stiffness = f,
            "maxt" => c.max_motor_torque = f,
            "vmax" => c.v_d_max = f,
            "seed" => s.plant.dual_worm.as_mut().unwrap().sensors.seed = f as u64,
            "md" => s.plant.dual_worm.as_mut().unwrap().mesh_damping = f,
            "v" => verbose = f as usize,
            _ => panic!("{k}"),
        }
    }
    let r = tools::reproduce::reedman_run::run(&s).unwrap();
    let mut maxe: f64 = 0.0; let mut maxs: f64 = 0.0; let mut tmax = 0.0;
    for (i, x) in r.samples.iter().enumerate() {
        let e = (x.x_ref - x.tip).norm();
        if e > maxe { tmax = x.t; }
        maxe = maxe.max(e);
        maxs = maxs.max((x.x_ref - x.tip_encoders).norm());
        let moved = x.drive_motion.iter().any(|m| m.abs() > 1e-9);
        if moved && (!x.gripped || x.force.norm() < 5.0) { println!("WITHOUT t {:.3} F {:.3} grip {} dm {:?}", x.t, x.force.norm(), x.gripped, x.drive_motion); }
        for n in 0..2 { if x.drive_motion[n].abs() > 1e-9 && x.drive_motion[n] * x.tau_act[n] <= 0.0 { println!("AGAINST t {:.3} j{} dm {:e} tau {:.3}", x.t, n, x.drive_motion[n], x.tau_act[n]); } }
        if verbose > 0 && i % verbose == 0 {
            println!("t {:.2} e {:.3} mm servo {:.3} ref ({:.4},{:.4}) tip ({:.4},{:.4}) F ({:.1},{:.1}) ptr ({:.2},{:.2}) tau ({:.2},{:.2}) grip {}", x.t, e*1e3, (x.x_ref - x.tip_encoders).norm()*1e3, x.x_ref[0], x.x_ref[1], x.tip[0], x.tip[1], x.force[0], x.force[1], x.pointer[0], x.pointer[1], x.tau_act[0], x.tau_act[1], x.gripped);
            println!("      motor {:?} cur {:?} dm {:?}", x.motor.map(|v| (v*1000.0).round()/1000.0), x.current.map(|v| (v*1000.0).round()/1000.0), x.drive_motion);
        }
    }
    let last = r.samples.last().unwrap();
    let c = s.trajectory.clone();
    let scenarios::TrajectoryConfig::GuidedCircle(g) = c else { panic!() };
    let ang = |p: arm_model::Vec2| (p[1]-g.center[1]).atan2(p[0]-g.center[0]);
    let mut prog = 0.0; let mut prev = ang(r.samples[0].x_ref);
    let mut lap = None;
    for x in &r.samples { let a = ang(x.x_ref); let mut d = a - prev; if d > 3.14 { d -= 6.283185307 } if d < -3.14 { d += 6.283185307 } prog += d; prev = a; if lap.is_none() && prog >= 6.2831853 - 1e-6 { lap = Some(x.t); } }
    println!("servo (encoder-side) max {:.3} mm, worst total at t {:.2}", maxs*1e3, tmax);
    println!("max error {:.3} mm, end t {:.2}, progress {:.3}, lap {:?}, truth {:?} fault {:?}", maxe*1e3, last.t, prog/6.283185307, lap, r.truth, r.fault);
    let mut kinds = std::collections::BTreeMap::new();
    for e in &r.events { *kinds.entry(e.kind.clone()).or_insert(0) += 1; }
    println!("events {:?}", kinds);
}
