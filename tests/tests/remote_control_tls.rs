//! Issue 14's remote control, with the real binaries on one host: a service-mode arm, `armloop
//! bridge` and `armloop ctl --zenoh` over loopback, with certificates the test makes with the
//! `openssl` CLI (installed from Debian's package when missing and root; a CA, the bridge's, an allowed operator's `op1` and an `intruder`'s, all
//! signed by that CA).
//!
//! Refused without TLS: the bridge will not serve remote control on a `tcp/` endpoint, nor
//! without its TLS files, and `ctl --zenoh` will not ask over `tcp/`. Off by default: a TLS
//! bridge without `--remote-control` answers nobody. With it: the intruder's certificate is
//! valid but not allowed, so zenoh's access control drops its `stop` (no answer, the arm's
//! state unchanged, nothing logged); the operator's `hold` and `stop` reach the arm (its state
//! from the controller itself) and each is logged in the run's `events.jsonl` as a
//! `remote_request` naming `cn=op1`; a remote `start` naming a file is refused by the bridge.

use armloop_tests::service::{output_text, state, wait_state, ArmUp};
use armloop_tests::{armloop, bin, binaries, scratch, serial, tolerant_of_host_stalls};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const ARM: &str = "rc1";
const HOST: &str = "rchost";
/// zenoh's session, the TLS handshakes and the arm's start on a shared 2-vCPU host.
const TIMEOUT: Duration = Duration::from_secs(60);

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("cannot run openssl (the test makes its certificates with it)");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        output_text(&out)
    );
}

/// The test's PKI in `dir`: `ca.pem`, and `<name>.pem`/`<name>.key` for each name, signed by
/// the CA, with the loopback address as the subject alternative name (the bridge's is checked
/// by the connecting side) and both TLS uses (each side may listen or connect).
fn make_certificates(dir: &Path, names: &[&str]) {
    let ec = [
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:prime256v1",
        "-nodes",
    ];
    let mut ca = vec!["req", "-x509"];
    ca.extend(ec);
    ca.extend([
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        "-days",
        "2",
        "-subj",
        "/CN=armloop-test-ca",
    ]);
    openssl(dir, &ca);
    std::fs::write(
        dir.join("ext.cnf"),
        "basicConstraints=CA:FALSE\nkeyUsage=digitalSignature\n\
         extendedKeyUsage=serverAuth,clientAuth\nsubjectAltName=IP:127.0.0.1,DNS:localhost\n",
    )
    .expect("ext.cnf");
    for name in names {
        let (key, csr, pem, subj) = (
            format!("{name}.key"),
            format!("{name}.csr"),
            format!("{name}.pem"),
            format!("/CN={name}"),
        );
        let mut req = vec!["req"];
        req.extend(ec);
        req.extend(["-keyout", &key, "-out", &csr, "-subj", &subj]);
        openssl(dir, &req);
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                &csr,
                "-CA",
                "ca.pem",
                "-CAkey",
                "ca.key",
                "-CAcreateserial",
                "-out",
                &pem,
                "-days",
                "2",
                "-extfile",
                "ext.cnf",
            ],
        );
    }
}

/// `--tls-ca/--tls-cert/--tls-key` of `name`'s certificate.
fn tls_flags(dir: &Path, name: &str) -> Vec<String> {
    vec![
        "--tls-ca".into(),
        dir.join("ca.pem").display().to_string(),
        "--tls-cert".into(),
        dir.join(format!("{name}.pem")).display().to_string(),
        "--tls-key".into(),
        dir.join(format!("{name}.key")).display().to_string(),
    ]
}

fn run(args: &[String]) -> Output {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    armloop(&args)
}

/// A bridge the test started, SIGTERMed (then SIGKILLed) when dropped.
struct Bridge {
    child: Child,
    log: PathBuf,
}

impl Bridge {
    fn start(args: &[String], log: PathBuf) -> Self {
        let child = Command::new(bin("armloop"))
            .arg("bridge")
            .args(args)
            .env("ARMLOOP_BIN_DIR", binaries())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).expect("bridge log"))
            .spawn()
            .expect("cannot start armloop bridge");
        let b = Self { child, log };
        let start = Instant::now();
        while !b.said().contains(&format!("arm {ARM}")) {
            assert!(
                start.elapsed() < TIMEOUT,
                "the bridge did not take up {ARM}: {}",
                b.said()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        b
    }

    fn said(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        armloop_tests::kill(self.child.id(), libc::SIGTERM);
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A loopback TCP port nobody listens on now.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind a free port");
    l.local_addr().expect("local address").port()
}

/// The arm's logged events (`events.jsonl` of its run folder) of kind `kind`.
fn logged(run_dir: &Path, kind: &str) -> Vec<serde_json::Value> {
    std::fs::read_to_string(run_dir.join("events.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|e| e["kind"] == kind)
        .collect()
}

/// `armloop ctl --zenoh ENDPOINT <tls of name> HOST/ARM args...`.
fn remote_ctl(endpoint: &str, dir: &Path, name: &str, args: &[&str]) -> Output {
    let mut all: Vec<String> = vec!["ctl".into(), "--zenoh".into(), endpoint.into()];
    all.extend(tls_flags(dir, name));
    all.push(format!("{HOST}/{ARM}"));
    all.extend(args.iter().map(|s| s.to_string()));
    run(&all)
}

/// Exit code 2 and one line of stderr holding `needle`.
fn refused(out: &Output, needle: &str, what: &str) {
    let said = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what} not refused: {}",
        output_text(out)
    );
    assert_eq!(
        said.trim().lines().count(),
        1,
        "{what}: not one line: {said}"
    );
    assert!(said.contains(needle), "{what}: `{needle}` not in: {said}");
}

/// Says how long the test has run at each phase (a slow phase is found in the log).
fn phase(t0: Instant, what: &str) {
    eprintln!("[{:6.1} s] {what}", t0.elapsed().as_secs_f64());
}

#[test]
fn remote_control_is_tls_only_allowed_names_only_and_every_request_is_logged_with_its_origin() {
    let _serial = serial();
    let t0 = Instant::now();
    armloop_testenv::apt::ensure("the test's certificates", "openssl", || {
        Command::new("openssl")
            .arg("version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let dir = scratch("remote_control_tls");
    make_certificates(&dir, &["bridge", "op1", "intruder"]);
    phase(t0, "certificates made");
    let scenario = dir.join("service.toml");
    let default = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml"),
    )
    .expect("default.toml");
    std::fs::write(&scenario, tolerant_of_host_stalls(&default, false)).expect("scenario");
    let run_dir = dir.join("run");
    let out = armloop(&[
        "up",
        "--scenario",
        scenario.to_str().unwrap(),
        "--arm",
        ARM,
        "--out",
        run_dir.to_str().unwrap(),
    ]);
    let _up = ArmUp::new(ARM, &run_dir);
    assert!(out.status.success(), "armloop up: {}", output_text(&out));
    phase(t0, "arm up");

    let port = free_port();
    let (tcp, tls) = (
        format!("tcp/127.0.0.1:{port}"),
        format!("tls/127.0.0.1:{port}"),
    );
    let bridge_args = |listen: &str, remote: bool| -> Vec<String> {
        let mut a: Vec<String> = vec![
            "--listen".into(),
            listen.into(),
            "--host".into(),
            HOST.into(),
        ];
        if remote {
            a.extend(["--remote-control".into(), "--allow-cn".into(), "op1".into()]);
        }
        a.extend(tls_flags(&dir, "bridge"));
        a
    };

    // Refused without TLS, by the bridge and by the requester alike.
    let mut args = vec!["bridge".to_string()];
    args.extend(bridge_args(&tcp, true));
    refused(
        &run(&args),
        "remote control runs over TLS only",
        "remote control on tcp/",
    );
    let out = armloop(&[
        "bridge",
        "--listen",
        &tls,
        "--remote-control",
        "--allow-cn",
        "op1",
    ]);
    refused(
        &out,
        "needs --tls-ca",
        "remote control without the TLS files",
    );
    let out = remote_ctl(&tcp, &dir, "op1", &["stop"]);
    refused(
        &out,
        "remote control runs over TLS only",
        "ctl --zenoh over tcp/",
    );
    phase(t0, "refused without TLS");

    // Off by default: a TLS bridge without --remote-control answers nobody.
    {
        let _b = Bridge::start(&bridge_args(&tls, false), dir.join("bridge-watch.log"));
        let out = remote_ctl(&tls, &dir, "op1", &["stop"]);
        refused(
            &out,
            "no answer from",
            "a request to a bridge without remote control",
        );
    }
    assert_eq!(
        state(ARM).0,
        "braked",
        "a request nobody served changed the arm"
    );
    phase(t0, "off by default");

    let bridge = Bridge::start(&bridge_args(&tls, true), dir.join("bridge.log"));
    phase(t0, "bridge with remote control up");
    // Any certificate the CA signed may watch.
    let mut watch = vec!["status".to_string(), "--zenoh".into(), tls.clone()];
    watch.extend(tls_flags(&dir, "intruder"));
    let out = run(&watch);
    assert!(
        out.status.success(),
        "status --zenoh over TLS: {}",
        output_text(&out)
    );
    assert!(
        output_text(&out).contains(&format!("{HOST}/{ARM}")),
        "{}",
        output_text(&out)
    );

    phase(t0, "watched");
    // A valid certificate whose name is not allowed: zenoh's access control drops the request.
    let out = remote_ctl(&tls, &dir, "intruder", &["stop"]);
    refused(
        &out,
        "certificate CN `intruder` is not allowed",
        "the intruder's stop",
    );
    assert_eq!(
        state(ARM).0,
        "braked",
        "the intruder's stop reached the arm"
    );
    assert!(
        !bridge.said().contains("intruder"),
        "the intruder's request reached the bridge's code: {}",
        bridge.said()
    );

    phase(t0, "intruder refused");
    // The operator's requests reach the arm and are logged with their origin.
    let out = remote_ctl(&tls, &dir, "op1", &["hold"]);
    assert!(out.status.success(), "remote hold: {}", output_text(&out));
    wait_state(ARM, "holding");
    let out = remote_ctl(&tls, &dir, "op1", &["start", "/etc/passwd"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "a remote start naming a file: {}",
        output_text(&out)
    );
    assert!(
        output_text(&out).contains("names a built-in scenario, not a file"),
        "{}",
        output_text(&out)
    );
    let out = remote_ctl(&tls, &dir, "op1", &["stop"]);
    assert!(out.status.success(), "remote stop: {}", output_text(&out));
    assert!(
        output_text(&out).starts_with("stop: done"),
        "{}",
        output_text(&out)
    );
    let (s, fault) = wait_state(ARM, "faulted");
    assert_eq!(s, "faulted");
    assert!(fault.contains("operator_stop"), "fault `{fault}`");

    phase(t0, "operator's requests done");
    let start = Instant::now();
    let remote = loop {
        let r = logged(&run_dir, "remote_request");
        if r.len() >= 2 || start.elapsed() > TIMEOUT {
            break r;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let reasons: Vec<&str> = remote.iter().filter_map(|e| e["reason"].as_str()).collect();
    assert_eq!(reasons.len(), 2, "{remote:?}");
    assert!(
        reasons[0].starts_with("hold from cn=op1 via zenoh (says "),
        "{reasons:?}"
    );
    assert!(
        reasons[1].starts_with("stop from cn=op1 via zenoh (says "),
        "{reasons:?}"
    );
    assert!(remote.iter().all(|e| e["source"] == "remote"), "{remote:?}");
    assert!(
        !reasons.iter().any(|r| r.contains("intruder")),
        "{reasons:?}"
    );
    let said = bridge.said();
    assert!(said.contains("remote control over TLS for op1"), "{said}");
    assert!(said.contains("/control/op1): done:"), "{said}");
}
