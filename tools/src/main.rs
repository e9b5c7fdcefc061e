//! `armloop`: run the controller and plant-emulator daemons, and read what they did.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use tools::launcher::{self, RunRequest};
use tools::summary;

#[derive(Parser)]
#[command(
    name = "armloop",
    version,
    about = "Hardware-in-the-loop real-time control of 2-DOF planar arms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario through the controller and plant-emulator daemons (real time, iceoryx2);
    /// with a `[hardware]` table, through hw-driver instead of plant-emulator.
    Run {
        /// Scenario file (default: the built-in Micro-Box Method 1 ellipse at 1 kHz).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Run length in seconds (default: one whole trajectory).
        #[arg(long)]
        duration: Option<f64>,
        /// Run folder (default: runs/<UTC timestamp>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// For a `[hardware] backend = "dynamixel"` scenario: start the emulated servo bus
        /// (`plant-emulator dxl-bus`) on a pseudo-terminal and point hw-driver at it instead of
        /// the scenario's serial port, so the real-hardware path runs with no servo attached.
        #[arg(long)]
        emulate_bus: bool,
        /// With --emulate-bus: the emulated bus paces its bytes at the scenario's baud rate.
        #[arg(long)]
        pace_bus: bool,
    },
    /// Run a scenario offline in one process, controller and plant in lockstep (faster than
    /// real time, repeatable bit for bit); writes telemetry.csv and summary.json like `run`.
    Simulate {
        /// Scenario file (default: the built-in default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Run length in seconds (default: one whole trajectory).
        #[arg(long)]
        duration: Option<f64>,
        /// Run folder (default: runs/<UTC timestamp>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Reproduce the experiments of papers 002 (Micro-Box), 001 (Suresh) and 000 (Reedman,
    /// the dual-worm arm): table beside the papers' numbers, PNG plots, reproduction.json.
    Reproduce {
        /// Which paper: microbox, suresh, reedman or all.
        which: tools::reproduce::Which,
        /// Output folder (default: runs/reproduce-<UTC timestamp>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run every experiment through the real daemons (real time) instead of offline.
        #[arg(long)]
        hil: bool,
    },
    /// Print a run folder's timing table and write its latency plots (PNG) into it.
    Report {
        /// The run folder `armloop run` printed.
        dir: PathBuf,
    },
    /// Measure the floor (bare loop, cyclictest, raw iceoryx2 ping-pong) and armloop side by side.
    Bench {
        /// Loop period in µs (100 = 10 kHz .. 10000 = 100 Hz).
        #[arg(long, default_value_t = 1000)]
        period_us: u64,
        /// Seconds per measurement.
        #[arg(long, default_value_t = 10)]
        duration: u64,
        /// SCHED_FIFO priority of the measured loops (the plant and pong sides get one less).
        #[arg(long, default_value_t = 80)]
        priority: u8,
        /// Repeat the whole bench this many times and show medians.
        #[arg(long, default_value_t = 1)]
        runs: u32,
        /// Folder for bench.json and the armloop runs (default: runs/bench-<UTC timestamp>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not run cyclictest even if it is installed.
        #[arg(long)]
        no_cyclictest: bool,
    },
    /// Check what real-time operation needs on this host and say what to change.
    Doctor {
        /// Remove the resources of dead iceoryx2 nodes first.
        #[arg(long)]
        clean_nodes: bool,
        /// Check this serial port (the servo bus) instead of the host: USB-serial adapter,
        /// access, FTDI latency timer.
        #[arg(long)]
        port: Option<PathBuf>,
    },
    /// Calibrate a Dynamixel arm's zero_offset and direction: with torque off, move each
    /// joint by hand to q = 0 and to a second known angle (prompts on stdin); with --sweep,
    /// estimate its torque constant instead.
    Calibrate {
        /// Scenario with [hardware] backend = "dynamixel".
        #[arg(long)]
        scenario: PathBuf,
        /// Serial port (default: the scenario's [hardware] port).
        #[arg(long)]
        port: Option<String>,
        /// Only this joint (1 or 2).
        #[arg(long)]
        joint: Option<usize>,
        /// The second known angle (rad, frame A).
        #[arg(long, default_value_t = std::f64::consts::FRAC_PI_2, allow_negative_numbers = true)]
        angle: f64,
        /// Instead of zero and direction: estimate torque_constant_nm_per_a with a slow current
        /// sweep per joint, the arm hanging free (vertical plane), against the arm model's gravity.
        #[arg(long)]
        sweep: bool,
        /// Write the [[hardware.joint]] tables to this new file (never overwritten).
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Kill and freeze either daemon at seeded moments and check the survivor's reaction
    /// (internal; `tools/measure/chaos.sh` runs it).
    /// Start one arm's daemons detached, the controller in service mode (README, Service mode).
    Up {
        /// Scenario file (default: the built-in default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Run folder (default: runs/<UTC timestamp>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Stop a service-mode arm's daemons: the controller first, then the plant.
    Down {
        /// The arm's name (`arm_name` of its scenario).
        arm: String,
    },
    /// Every live arm on this host: its processes and its service-mode controller's state.
    Status,
    /// Send one request to a service-mode arm's controller and print its answer.
    Ctl {
        /// The arm's name.
        arm: String,
        /// status, start, hold, stop or rearm.
        request: String,
        /// start: the trajectory's source, a built-in scenario's name or a scenario file.
        trajectory: Option<String>,
        /// start: take the law (`[controller] law` and `[law]`) from this built-in scenario or file.
        #[arg(long)]
        law: Option<String>,
    },
    /// The live monitor of one arm or of every live arm (terminal UI; README, Live monitor).
    Monitor {
        /// The arm's name (default: every live arm, Tab to switch).
        arm: Option<String>,
        /// Print one JSON snapshot (a second of telemetry) and exit; needs --json.
        #[arg(long, requires = "json")]
        once: bool,
        /// With --once: the snapshot as JSON (the only form).
        #[arg(long, requires = "once")]
        json: bool,
    },
    #[command(name = "chaos", hide = true)]
    Chaos {
        /// Trials.
        #[arg(long, default_value_t = 200)]
        runs: u32,
        /// Seed of the victims, kinds and moments.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder (default: runs/<UTC timestamp>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The pong side of `armloop bench`'s ping-pong (internal).
    #[command(name = "__pong", hide = true)]
    Pong {
        #[arg(long)]
        arm: String,
        #[arg(long)]
        priority: u8,
        #[arg(long)]
        cpu: Option<usize>,
        #[arg(long)]
        max_s: f64,
    },
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Simulate {
            scenario,
            duration,
            out,
        } => tools::simulate::command(&tools::simulate::SimulateRequest {
            scenario,
            duration_s: duration,
            out,
        }),
        Command::Reproduce { which, out, hil } => tools::reproduce::command(which, out, hil),
        Command::Report { dir } => tools::commands::report(&dir),
        Command::Bench {
            period_us,
            duration,
            priority,
            runs,
            out,
            no_cyclictest,
        } => tools::commands::bench(&tools::bench::BenchRequest {
            period_us,
            duration_s: duration,
            priority,
            runs,
            out,
            skip_cyclictest: no_cyclictest,
            ..Default::default()
        }),
        Command::Up { scenario, out } => tools::service::up::command(scenario, out),
        Command::Down { arm } => tools::service::down::command(&arm),
        Command::Status => tools::service::status::command(),
        Command::Ctl {
            arm,
            request,
            trajectory,
            law,
        } => tools::service::ctl::command(&arm, &request, trajectory.as_deref(), law.as_deref()),
        Command::Monitor { arm, once, .. } => tools::monitor::command(arm.as_deref(), once),
        Command::Chaos { runs, seed, out } => {
            tools::chaos::command(&tools::chaos::ChaosRequest { runs, seed, out })
        }
        Command::Doctor {
            port: Some(port), ..
        } => tools::commands::doctor_port(&port),
        Command::Doctor { clean_nodes, .. } => tools::commands::doctor(clean_nodes),
        Command::Calibrate {
            scenario,
            port,
            joint,
            angle,
            sweep,
            write,
        } => tools::commands::calibrate(&tools::calibrate::CalibrateRequest {
            scenario,
            port,
            joint,
            angle_rad: angle,
            sweep,
            write,
        }),
        Command::Pong {
            arm,
            priority,
            cpu,
            max_s,
        } => tools::commands::pong(&arm, priority, cpu, max_s),
        Command::Run {
            scenario,
            duration,
            out,
            emulate_bus,
            pace_bus,
        } => {
            let req = RunRequest {
                scenario,
                duration_s: duration,
                out,
            };
            let opts = launcher::LaunchOptions {
                emulate_bus,
                pace_bus,
            };
            match launcher::run_with(&req, &opts) {
                Ok(outcome) => {
                    let dir = outcome.dir.display().to_string();
                    if let Some(s) = &outcome.summary {
                        print!("{}", summary::render(s, &dir));
                    }
                    match outcome.failure {
                        None if outcome.ok => ExitCode::SUCCESS,
                        None => {
                            eprintln!(
                                "armloop: the controller wrote no report; see {dir}/controller.log"
                            );
                            ExitCode::from(1)
                        }
                        Some(f) => {
                            eprintln!("armloop: run failed: {f}");
                            ExitCode::from(1)
                        }
                    }
                }
                Err(e) => {
                    eprintln!("armloop: error: {e}");
                    ExitCode::from(2)
                }
            }
        }
    }
}
