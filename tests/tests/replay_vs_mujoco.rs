//! `plant-emulator replay` against MuJoCo (an independent rigid-body engine): 2 s of 1 kHz
//! torque profiles, with and without gravity and damping, must agree to 1e-6 rad.
//! MuJoCo and numpy come from the tests' own Python environment (`armloop_testenv::python`:
//! `target/pyenv/`, built on first use from `tools/verify/requirements.txt`).

use armloop_testenv::require_python;
use armloop_tests::{bin, scratch, workspace_root};
use std::path::Path;
use std::process::Command;

fn check(arm: &Path, dir: &Path, label: &str, x0: &str) {
    let script = workspace_root().join("tools/verify/replay_vs_mujoco.py");
    let tau = dir.join(format!("{label}-tau.csv"));
    let traj = dir.join(format!("{label}-traj.csv"));
    let gen = Command::new(require_python())
        .arg(&script)
        .args([
            "gen",
            "--arm",
            arm.to_str().unwrap(),
            "--out",
            tau.to_str().unwrap(),
            "--seed",
            "7",
        ])
        .output()
        .unwrap();
    assert!(
        gen.status.success(),
        "{label}: gen failed: {}",
        String::from_utf8_lossy(&gen.stderr)
    );
    let replay = Command::new(bin("plant-emulator"))
        .args([
            "replay",
            "--arm",
            arm.to_str().unwrap(),
            "--torques",
            tau.to_str().unwrap(),
        ])
        .arg(format!("--x0={x0}"))
        .args(["--out", traj.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        replay.status.success(),
        "{label}: replay failed: {}",
        String::from_utf8_lossy(&replay.stderr)
    );
    let rows = std::fs::read_to_string(&traj).unwrap().lines().count();
    assert_eq!(
        rows,
        2001 + 1,
        "{label}: one row per torque row plus the header"
    );
    let out = Command::new(require_python())
        .arg(&script)
        .args([
            "check",
            "--arm",
            arm.to_str().unwrap(),
            "--torques",
            tau.to_str().unwrap(),
        ])
        .arg(format!("--x0={x0}"))
        .args(["--traj", traj.to_str().unwrap(), "--tol", "1e-6"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{label}: replay and MuJoCo disagree:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn variant(
    src: &Path,
    dir: &Path,
    label: &str,
    gravity: bool,
    damping: bool,
) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(src).unwrap();
    if !gravity {
        let start = text.find("gravity").unwrap();
        let end = start + text[start..].find('\n').unwrap();
        text.replace_range(start..end, "gravity = 0.0");
    }
    if !damping {
        text = text
            .lines()
            .map(|l| {
                if l.trim_start().starts_with("damping") {
                    "damping = 0.0".to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
    }
    let p = dir.join(format!("{label}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn replay_agrees_with_mujoco_with_and_without_gravity_and_damping() {
    let modules = Command::new(require_python())
        .args(["-c", "import mujoco, numpy"])
        .output()
        .unwrap();
    assert!(
        modules.status.success(),
        "the tests' Python environment lacks mujoco or numpy: {}",
        String::from_utf8_lossy(&modules.stderr)
    );
    let dir = scratch("replay_vs_mujoco");
    let arms = workspace_root().join("scenarios/arms");
    for (arm, gravity, damping) in [
        ("suresh", true, true),
        ("suresh", true, false),
        ("suresh", false, true),
        ("suresh", false, false),
        ("microbox", false, true),
        ("reedman", false, false),
    ] {
        let label = format!("{arm}-g{}-d{}", gravity as u8, damping as u8);
        let path = variant(
            &arms.join(format!("{arm}.toml")),
            &dir,
            &label,
            gravity,
            damping,
        );
        check(&path, &dir, &label, "0.3,0.9,0.5,-0.5");
    }
}

#[test]
fn replay_rejects_a_malformed_torque_file_naming_it() {
    let dir = scratch("replay_bad_input");
    let tau = dir.join("tau.csv");
    std::fs::write(&tau, "t,tau1,tau2\n0,0,0\n0.001,1,oops\n").unwrap();
    let out = Command::new(bin("plant-emulator"))
        .args([
            "replay",
            "--arm",
            workspace_root()
                .join("scenarios/arms/suresh.toml")
                .to_str()
                .unwrap(),
            "--torques",
            tau.to_str().unwrap(),
            "--x0=0,0,0,0",
            "--out",
            dir.join("traj.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("tau.csv") && stderr.contains("line 3") && stderr.contains("tau2"),
        "{stderr}"
    );
    assert!(!dir.join("traj.csv").exists(), "no output for bad input");
}
