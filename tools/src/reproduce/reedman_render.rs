//! The table `armloop reproduce reedman` prints: each figure of paper 000 beside the paper's
//! own ([`PAPER`], SEEDS-SPEC §1.4) and what the emulated rig gave.

use super::reedman::{ReedmanResult, PAPER};

fn mm(v: f64) -> String {
    format!("{:.3}", v * 1e3)
}

/// The table beside the paper's figures.
pub fn render(r: &ReedmanResult) -> String {
    let p = &r.pointer_push;
    let mut s = String::new();
    s += "\n000 Reedman & Bouazza-Marouf, guided 50 mm circle on the dual-worm arm (true tip vs P(s))\n";
    s += "  quantity                                   paper          here\n";
    s += &format!(
        "  peak |e| (mm), compliance on               {:<15}{}\n",
        format!("< {:.1}", PAPER.max_error_m * 1e3),
        mm(r.max_error_m)
    );
    s += &format!(
        "  peak |e_x| (mm)                            {:<15}{}\n",
        format!("<= {:.1}", PAPER.max_x_error_m * 1e3),
        mm(r.max_x_error_m)
    );
    s += &format!(
        "  peak |e_y| (mm)                            {:<15}{}\n",
        format!("<= {:.1}", PAPER.max_y_error_m * 1e3),
        mm(r.max_y_error_m)
    );
    s += &format!(
        "  RMS |e| (mm)                               -              {}\n",
        mm(r.rms_error_m)
    );
    s += &format!(
        "  peak |e| (mm), compliance off              -              {}\n",
        mm(r.pointer_push_rigid.max_error_m)
    );
    s += &format!(
        "  static test, 10 N along y -> y (mm)        {:<15}{:.3}\n",
        format!("~{}", PAPER.static_deflection_y_mm_per_10n),
        r.static_deflection_y_mm_per_10n
    );
    s += &format!(
        "  static test, 10 N along x -> x (mm)        {:<15}{:.3}\n",
        format!("~{}", PAPER.static_deflection_x_mm_per_10n),
        r.static_deflection_x_mm_per_10n
    );
    s += &format!(
        "  lap time (s)                               -              {}\n",
        r.lap_time_s
            .map(|t| format!("{t:.1}"))
            .unwrap_or_else(|| "not completed".to_string())
    );
    s += &format!(
        "  lap share in {:.0} s: pointer / tangent      pointer works  {:.3} / {:.3}\n",
        p.duration_s, r.pointer_push.progress_fraction, r.tangent_push.progress_fraction
    );
    s += &format!(
        "  joint reversal test, error (mm): single / dual  no backlash  {} / {} (ratio {:.1})\n",
        mm(r.reversal_error_single_worm_m),
        mm(r.reversal_error_unwinding_m),
        r.reversal_error_single_worm_m / r.reversal_error_unwinding_m.max(1e-12)
    );
    s += &format!(
        "  circle, error near joint reversals (mm): single / dual (compliance off)   {} / {}\n",
        mm(r.single_worm_rigid.reversal_error_m),
        mm(r.pointer_push_rigid.reversal_error_m)
    );
    s += &format!(
        "  motion against / without the user          none           {} / {} periods (all runs, plant truth)\n",
        r.motion_against_user_samples, r.motion_without_user_samples
    );
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{}..{}", mm(lo), mm(hi))
    };
    s += &format!(
        "  peak |e| (mm) over {} noise seeds: on / off compliance                  {} / {}\n",
        r.seed_sweep.seeds.len(),
        range(&r.seed_sweep.max_error_m),
        range(&r.seed_sweep.max_error_rigid_m)
    );
    for u in [&r.unpowered_dual_worm, &r.unpowered_single_worm] {
        s += &format!(
            "  50 N unpowered, {:<11}: worm turned   none           {:.1e} rad; tip moved {} mm (compliance + backlash allow {})\n",
            u.drive,
            u.max_worm_rotation_rad,
            mm(u.max_tip_displacement_m),
            mm(u.allowed_m)
        );
    }
    s += &format!(
        "  alarm above {:.0} N                          alarm          {} force_over_max event(s)\n",
        r.alarm.threshold_n, r.alarm.force_over_max_events
    );
    s += &format!(
        "  tangent push outside eq. (1)'s cone        'no motion'    {:.0} % of the circle\n",
        r.tangent_outside_cone_fraction * 100.0
    );
    if let Some(h) = &r.hil_pointer {
        s += &format!(
            "  HIL (daemons): peak encoder-side |e| {} mm, lap share {:.3}\n",
            mm(h.max_encoder_error_m),
            h.progress_fraction
        );
    }
    s
}
