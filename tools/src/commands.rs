//! The bodies of the `report`, `bench`, `doctor` and `__pong` subcommands: run, print, and
//! turn the outcome into the process exit status (main.rs only parses arguments).

use crate::{bench, doctor, pingpong, report};
use armloop_rt::RtRequest;
use std::path::Path;
use std::process::ExitCode;

/// `armloop report DIR`.
pub fn report(dir: &Path) -> ExitCode {
    match report::build(dir) {
        Ok(r) => {
            print!("{}", report::render(&r));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop report: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `armloop bench`.
pub fn bench(req: &bench::BenchRequest) -> ExitCode {
    match bench::run(req) {
        Ok((dir, r)) => {
            print!("{}", bench::render(&r, &dir));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop bench: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `armloop bench --compare A.json B.json`: 0, or 2 when a file is not a readable bench.json.
pub fn bench_compare(a: &std::path::Path, b: &std::path::Path) -> ExitCode {
    match bench::compare::compare_files(a, b) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("armloop bench --compare: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `armloop doctor [--scenario FILE]`: 0 when every check is OK, 1 with warnings, 2 with
/// failures (or a scenario that does not load). The scenario (default: the default one) gives
/// the priority, the CPUs and the wake-up whose budget is judged.
pub fn doctor(clean_nodes: bool, scenario: Option<&std::path::Path>) -> ExitCode {
    if clean_nodes {
        let (cleaned, failed) = ipc_types::cleanup_dead_nodes();
        println!("armloop doctor: removed the resources of {cleaned} dead iceoryx2 node(s), {failed} could not be removed");
    }
    let base = match scenario {
        Some(path) => match scenarios::Scenario::load(path) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("armloop doctor: {e}");
                return ExitCode::from(2);
            }
        },
        None => scenarios::Scenario::builtin(scenarios::DEFAULT_SCENARIO).ok(),
    };
    let priority = base
        .as_ref()
        .and_then(|s| s.rt.controller.fifo_priority)
        .unwrap_or(80);
    let cpus: Vec<usize> = base
        .as_ref()
        .map(|s| {
            [s.rt.controller.cpu, s.rt.plant.cpu]
                .into_iter()
                .flatten()
                .collect()
        })
        .unwrap_or_default();
    let spin = base.as_ref().and_then(|s| {
        (s.timing.spin_ns() > 0).then_some(doctor::SpinUse {
            spin_us: s.timing.spin_us,
            period_us: s.timing.period_us,
        })
    });
    let checks = doctor::run_checks(priority, &cpus, spin);
    print!("{}", doctor::render(&checks));
    match doctor::worst(&checks) {
        doctor::Level::Ok => ExitCode::SUCCESS,
        doctor::Level::Warn => ExitCode::from(1),
        doctor::Level::Fail => ExitCode::from(2),
    }
}

/// `armloop doctor --port PORT`: the serial port checks; exit 0 OK, 1 WARN, 2 FAIL.
pub fn doctor_port(port: &std::path::Path) -> ExitCode {
    let sysfs = hw_driver::dynamixel::latency::sysfs_root();
    let checks = doctor::port_checks(port, &sysfs);
    print!("{}", doctor::render_port(port, &checks));
    match doctor::worst(&checks) {
        doctor::Level::Ok => ExitCode::SUCCESS,
        doctor::Level::Warn => ExitCode::from(1),
        doctor::Level::Fail => ExitCode::from(2),
    }
}

/// `armloop calibrate`: prompts on stdout, answers from stdin; exit 0 done, 2 refused/failed.
pub fn calibrate(req: &crate::calibrate::CalibrateRequest) -> ExitCode {
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut out = std::io::stdout();
    match crate::calibrate::run(req, &mut input, &mut out) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armloop calibrate: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `armloop __pong` (bench internal).
pub fn pong(arm: &str, priority: u8, cpu: Option<usize>, max_s: f64) -> ExitCode {
    let rt = RtRequest {
        fifo_priority: Some(priority),
        cpu,
        lock_memory: true,
        hold_cpu_dma_latency: true,
        housekeeping_cpus: None,
    };
    match pingpong::run_pong(arm, &rt, max_s) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armloop __pong: error: {e}");
            ExitCode::from(2)
        }
    }
}
