//! Issue 13's systemd units: `armloop install-units` writes the three template units, the
//! host's zenoh bridge unit (issue 14: one per host, not real time) and, per
//! `--scenario`, the arm's scenario and the drop-in binding its controller to the backend the
//! scenario names (the plant for an emulated arm, hw-driver for a Dynamixel one); every unit
//! and drop-in passes `systemd-analyze verify` with no complaint (systemd is installed through
//! apt when missing). Bad input (an unknown user, an unwritable folder, a bad scenario, two
//! scenarios of one arm) is refused with its reason and nothing is written.

use armloop_tests::{armloop, binaries, scratch, workspace_root};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn install(args: &[&str]) -> Output {
    let mut all = vec!["install-units"];
    all.extend_from_slice(args);
    armloop(&all)
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn have_systemd_analyze() -> bool {
    Command::new("systemd-analyze")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `systemd-analyze verify` of `units`: (exit code, everything it printed).
fn verify(units: &[PathBuf]) -> (Option<i32>, String) {
    let out = Command::new("systemd-analyze")
        .arg("verify")
        .args(units)
        .output()
        .expect("cannot run systemd-analyze");
    (out.status.code(), text(&out))
}

/// A copy of scenario `name` with `arm_name` set to `arm`, written into `dir`.
fn scenario_for(dir: &Path, name: &str, arm: &str) -> String {
    let text =
        std::fs::read_to_string(workspace_root().join("scenarios").join(name)).expect("scenario");
    assert!(text.contains("arm_name = \"arm0\""), "{name} names arm0");
    let path = dir.join(format!("{arm}.toml"));
    std::fs::write(
        &path,
        text.replacen("arm_name = \"arm0\"", &format!("arm_name = \"{arm}\""), 1),
    )
    .expect("write scenario");
    path.display().to_string()
}

/// Every file under `dir`, relative, sorted.
fn files_under(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(d) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push(p.strip_prefix(base).expect("under").display().to_string());
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

#[test]
fn units_and_drop_ins_pass_systemd_analyze_verify() {
    armloop_testenv::apt::ensure("systemd-analyze verify", "systemd", have_systemd_analyze)
        .expect("systemd-analyze is needed");
    let dir = scratch("systemd_units_verify");
    let units = dir.join("units");
    let etc = dir.join("etc");
    let emulated = scenario_for(&dir, "default.toml", "u0");
    let dynamixel = scenario_for(&dir, "xm430-ellipse-1khz.toml", "u1");
    let bin_dir = binaries().display().to_string();
    let out = install(&[
        "--user",
        "root",
        "--dir",
        &units.display().to_string(),
        "--config-dir",
        &etc.display().to_string(),
        "--bin-dir",
        &bin_dir,
        "--scenario",
        &emulated,
        "--scenario",
        &dynamixel,
    ]);
    assert!(out.status.success(), "install-units failed: {}", text(&out));
    assert_eq!(
        files_under(&units),
        vec![
            "armloop-bridge.service",
            "armloop-controller@.service",
            "armloop-controller@u0.service.d/backend.conf",
            "armloop-controller@u1.service.d/backend.conf",
            "armloop-driver@.service",
            "armloop-plant@.service",
        ]
    );
    assert_eq!(files_under(&etc), vec!["u0.toml", "u1.toml"]);
    // The scenarios are installed as they were given.
    assert_eq!(
        std::fs::read_to_string(etc.join("u1.toml")).expect("u1"),
        std::fs::read_to_string(&dynamixel).expect("given")
    );
    // Each arm's controller is bound to the backend its scenario names.
    let dropin = |arm: &str| {
        std::fs::read_to_string(
            units.join(format!("armloop-controller@{arm}.service.d/backend.conf")),
        )
        .expect("drop-in")
    };
    assert!(dropin("u0").contains("BindsTo=armloop-plant@u0.service\n"));
    assert!(dropin("u0").contains("After=armloop-plant@u0.service\n"));
    assert!(dropin("u1").contains("BindsTo=armloop-driver@u1.service\n"));
    assert!(dropin("u1").contains("After=armloop-driver@u1.service\n"));
    for t in [
        "armloop-plant@.service",
        "armloop-driver@.service",
        "armloop-controller@.service",
    ] {
        let unit = std::fs::read_to_string(units.join(t)).expect("unit");
        for line in [
            "Type=notify",
            "NotifyAccess=main",
            "WatchdogSec=2s",
            "User=root",
            "RemoveIPC=no",
            "PrivateTmp=no",
            "LimitMEMLOCK=infinity",
            "LimitRTPRIO=99",
            "Restart=on-failure",
            "StateDirectory=armloop/%i",
        ] {
            assert!(
                unit.lines().any(|l| l == line),
                "{t} lacks `{line}`:\n{unit}"
            );
        }
        assert!(
            unit.contains(&format!("ExecStart={bin_dir}/")),
            "{t} does not start a binary of {bin_dir}"
        );
    }

    // The bridge: one unit for the host, `armloop bridge` with the host's zenoh config, the
    // daemons' user and iceoryx2 root, not real time (no notify, no RT limits).
    let bridge = std::fs::read_to_string(units.join("armloop-bridge.service")).expect("bridge");
    let config = etc.join("bridge.json5").display().to_string();
    for line in [
        "Type=simple".to_string(),
        format!("ExecStart={bin_dir}/armloop bridge --config {config}"),
        format!("AssertPathExists={config}"),
        "User=root".to_string(),
        "RemoveIPC=no".to_string(),
        "PrivateTmp=no".to_string(),
        "Nice=10".to_string(),
        "Restart=on-failure".to_string(),
    ] {
        assert!(
            bridge.lines().any(|l| l == line),
            "armloop-bridge.service lacks `{line}`:\n{bridge}"
        );
    }
    assert!(
        bridge
            .lines()
            .any(|l| l.starts_with("Environment=ARMLOOP_IPC_ROOT=/")),
        "{bridge}"
    );
    for absent in ["LimitRTPRIO", "WatchdogSec", "CPUSchedulingPolicy", "%i"] {
        assert!(
            !bridge.contains(absent),
            "the bridge unit has {absent}:\n{bridge}"
        );
    }

    // Instances as systemd would load them (the template under the instance's name, with the
    // arm's drop-in folder beside it).
    let mut all: Vec<PathBuf> = [
        "armloop-bridge.service",
        "armloop-plant@.service",
        "armloop-driver@.service",
        "armloop-controller@.service",
    ]
    .iter()
    .map(|t| units.join(t))
    .collect();
    for (instance, template) in [
        ("armloop-plant@u0.service", "armloop-plant@.service"),
        ("armloop-driver@u1.service", "armloop-driver@.service"),
        (
            "armloop-controller@u0.service",
            "armloop-controller@.service",
        ),
        (
            "armloop-controller@u1.service",
            "armloop-controller@.service",
        ),
    ] {
        std::os::unix::fs::symlink(template, units.join(instance)).expect("instance link");
        all.push(units.join(instance));
    }
    let (code, said) = verify(&all);
    assert_eq!(code, Some(0), "systemd-analyze verify failed:\n{said}");
    assert!(
        said.trim().is_empty(),
        "systemd-analyze verify complained:\n{said}"
    );

    // The drop-ins are read by that verification: a broken one is reported.
    let broken = units.join("armloop-controller@u1.service.d/backend.conf");
    let good = std::fs::read_to_string(&broken).expect("drop-in");
    std::fs::write(&broken, format!("{good}NoSuchDirective=1\n")).expect("break it");
    let (_, said) = verify(&[units.join("armloop-controller@u1.service")]);
    assert!(
        said.contains("backend.conf") && said.contains("NoSuchDirective"),
        "verify did not read the drop-in:\n{said}"
    );
}

#[test]
fn bad_input_is_refused_and_nothing_is_written() {
    let dir = scratch("systemd_units_refused");
    let units = dir.join("units");
    let etc = dir.join("etc");
    let good = scenario_for(&dir, "default.toml", "u0");
    let bin_dir = binaries().display().to_string();
    let run = |user: &str, unit_dir: &Path, scenarios: &[&str]| {
        let unit_dir = unit_dir.display().to_string();
        let etc = etc.display().to_string();
        let mut args = vec![
            "--user",
            user,
            "--dir",
            &unit_dir,
            "--config-dir",
            &etc,
            "--bin-dir",
            &bin_dir,
        ];
        for s in scenarios {
            args.push("--scenario");
            args.push(s);
        }
        let out = install(&args);
        assert_eq!(out.status.code(), Some(2), "not refused: {}", text(&out));
        text(&out)
    };

    let said = run("no-such-armloop-user", &units, &[&good]);
    assert!(
        said.contains("UnknownUser") && said.contains("no-such-armloop-user"),
        "{said}"
    );

    // A folder that cannot be created (its parent is a file).
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a folder").expect("blocker");
    let said = run("root", &blocker.join("units"), &[&good]);
    assert!(
        said.contains("Unwritable") && said.contains("a-file"),
        "{said}"
    );

    let malformed = dir.join("malformed.toml");
    std::fs::write(&malformed, "[timing\nperiod_us = 1000\n").expect("malformed");
    let said = run("root", &units, &[&good, &malformed.display().to_string()]);
    assert!(
        said.contains("BadScenario") && said.contains("malformed.toml"),
        "{said}"
    );

    let said = run("root", &units, &["/no/such/scenario.toml"]);
    assert!(said.contains("BadScenario"), "{said}");

    let twin = dir.join("twin");
    std::fs::create_dir_all(&twin).expect("twin");
    let twin = scenario_for(&twin, "default.toml", "u0");
    let said = run("root", &units, &[&good, &twin]);
    assert!(
        said.contains("DuplicateArm") && said.contains("`u0`"),
        "{said}"
    );

    // None of these wrote anything, nor created the folders.
    assert!(!units.exists(), "{:?}", files_under(&units));
    assert!(!etc.exists(), "{:?}", files_under(&etc));
    assert!(!blocker.join("units").exists());
}
