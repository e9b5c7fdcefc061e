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

/// The TLS files of a zenoh link (README, Across machines): all three or none.
#[derive(clap::Args, Debug, Clone)]
struct TlsArgs {
    /// The certificate authority (PEM) that signed both sides' certificates.
    #[arg(long, value_name = "FILE")]
    tls_ca: Option<PathBuf>,
    /// This side's certificate (PEM); its common name is who this side is.
    #[arg(long, value_name = "FILE")]
    tls_cert: Option<PathBuf>,
    /// This side's private key (PEM).
    #[arg(long, value_name = "FILE")]
    tls_key: Option<PathBuf>,
}

impl TlsArgs {
    fn files(self) -> Result<Option<tools::fleet::TlsFiles>, ExitCode> {
        tools::fleet::TlsFiles::from_flags(self.tls_ca, self.tls_cert, self.tls_key).map_err(|e| {
            eprintln!("armloop: {e}");
            ExitCode::from(2)
        })
    }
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
        /// Instead of the floor: N service-mode arms at once, each looping the default
        /// trajectory for --duration s; per-arm figures into bench-arms.json (README, Many arms).
        #[arg(long)]
        arms: Option<usize>,
        /// With --arms: SIGKILL this arm's plant (0-based) --at T s into the window.
        #[arg(long, requires = "at")]
        kill_plant: Option<usize>,
        /// With --kill-plant: seconds into the window.
        #[arg(long, requires = "kill_plant")]
        at: Option<f64>,
        /// Instead of measuring: print two bench.json files side by side (hosts, loads, every
        /// ratio and figure with B / A).
        #[arg(long, num_args = 2, value_names = ["A", "B"], conflicts_with = "arms")]
        compare: Option<Vec<PathBuf>>,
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
        /// Judge the host for this scenario's priority, CPUs and wake-up (`[timing] wake`;
        /// default: the default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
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
    /// Start one arm's daemons detached, the controller in service mode (README, Service mode).
    Up {
        /// Scenario file (default: the built-in default scenario).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// The arm's name instead of the scenario's `arm_name` (one scenario, several arms).
        #[arg(long)]
        arm: Option<String>,
        /// Run folder (default: runs/<UTC timestamp>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Stop a service-mode arm's daemons: the controller first, then the plant.
    Down {
        /// The arm's name (`arm_name` of its scenario).
        arm: String,
    },
    /// Every live arm on this host: its processes and its service-mode controller's state;
    /// with --zenoh, every arm of every host the bridge at ENDPOINT reaches.
    Status {
        /// A bridge's zenoh endpoint (e.g. tcp/10.0.0.5:7447): the fleet seen through it.
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        #[command(flatten)]
        tls: TlsArgs,
    },
    /// Send one request to a service-mode arm's controller and print its answer; with
    /// --zenoh, to HOST/ARM through that host's bridge (TLS only, `bridge --remote-control`).
    Ctl {
        /// The arm's name (HOST/ARM with --zenoh).
        arm: String,
        /// status, start, hold, stop or rearm.
        request: String,
        /// start: the trajectory's source, a built-in scenario's name or a scenario file.
        trajectory: Option<String>,
        /// start: take the law (`[controller] law` and `[law]`) from this built-in scenario or file.
        #[arg(long)]
        law: Option<String>,
        /// A remote arm's bridge endpoint (tls/ADDR:PORT); needs the --tls-* files.
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        #[command(flatten)]
        tls: TlsArgs,
    },
    /// The iceoryx2 config file that lets iceoryx2's own tools (`iox2 service list`, `iox2
    /// node list`) see this root's armloop services: printed, or written as
    /// DIR/config/iceoryx2.toml.
    #[command(name = "iox2-config")]
    Iox2Config {
        /// Write DIR/config/iceoryx2.toml instead of printing it.
        #[arg(long, value_name = "DIR")]
        write: Option<PathBuf>,
        /// Replace an existing DIR/config/iceoryx2.toml with other content.
        #[arg(long, requires = "write")]
        force: bool,
    },
    /// Write the systemd template units of the daemons (and, per `--scenario`, the arm's
    /// scenario and its controller's backend binding) (README, Running under systemd).
    InstallUnits {
        /// `User=` of every unit (default: the user running this command).
        #[arg(long)]
        user: Option<String>,
        /// Unit folder (default: /etc/systemd/system).
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Folder of the per-arm scenarios `<arm>.toml` (default: /etc/armloop).
        #[arg(long)]
        config_dir: Option<PathBuf>,
        /// Folder of controller, plant-emulator, hw-driver and armloop (default: beside armloop).
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// A scenario to install for its arm (repeatable, one per arm).
        #[arg(long)]
        scenario: Vec<PathBuf>,
    },
    /// Publish every live arm's telemetry, events and status on zenoh, for other hosts
    /// (README, Across machines). Multicast scouting is off: only the endpoints named are used.
    Bridge {
        /// Listen for peers and clients on ENDPOINT (tcp/ADDR:PORT or tls/ADDR:PORT; repeatable).
        #[arg(long, value_name = "ENDPOINT")]
        listen: Vec<String>,
        /// Connect to a router or peer at ENDPOINT (repeatable).
        #[arg(long, value_name = "ENDPOINT")]
        connect: Vec<String>,
        /// A zenoh json5 configuration file; the flags override it.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// zenoh mode (default: the file's, else peer).
        #[arg(long, value_enum)]
        mode: Option<tools::bridge::config::Mode>,
        /// Telemetry sent per arm: `all` (every cycle) or N frames a second [default: 100].
        #[arg(long, value_name = "N|all", value_parser = tools::bridge::parse_rate)]
        telemetry_hz: Option<tools::bridge::decimate::Rate>,
        /// The host name in the key expressions (default: this machine's host name).
        #[arg(long, value_name = "NAME")]
        host: Option<String>,
        /// Serve the arms' control requests from other hosts: TLS endpoints only, the --tls-*
        /// files, and --allow-cn for who may ask (every request is logged as an event).
        #[arg(long)]
        remote_control: bool,
        /// A certificate common name that may send requests (repeatable).
        #[arg(long, value_name = "NAME", requires = "remote_control")]
        allow_cn: Vec<String>,
        #[command(flatten)]
        tls: TlsArgs,
    },
    /// Run the default arm (or a scenario's) in service mode for DURATION, its trajectory
    /// looped, re-armed after a host stall's fault, and write soak-report.json and .md
    /// (README, Soak; `tools/measure/soak.sh` adds the load).
    Soak {
        /// How long: seconds, or with s, m or h (20s, 10m, 1h).
        #[arg(long, value_parser = tools::soak::parse_duration)]
        duration: f64,
        /// Soak folder (the arm's run folder is OUT/run; default: runs/<UTC timestamp>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Scenario file (default: the built-in default scenario); its trajectory is looped.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Window of the report's per-window figures.
        #[arg(long, default_value = "10m", value_parser = tools::soak::parse_duration)]
        window: f64,
        /// Seconds between RSS, /dev/shm and disk samples.
        #[arg(long, default_value_t = tools::soak::SAMPLE_S)]
        sample: f64,
        /// Most disk the run folder may use (MiB) for "disk bounded" to pass.
        #[arg(long, default_value_t = tools::soak::DISK_LIMIT_MIB)]
        disk_limit_mib: u64,
    },
    /// The live monitor of one arm or of every live arm (terminal UI; README, Live monitor).
    Monitor {
        /// The arm's name (default: every live arm, Tab to switch); with --zenoh, ARM or
        /// HOST/ARM.
        arm: Option<String>,
        /// A bridge's zenoh endpoint (e.g. tcp/10.0.0.5:7447): monitor the arms it reaches.
        #[arg(long, value_name = "ENDPOINT")]
        zenoh: Option<String>,
        #[command(flatten)]
        tls: TlsArgs,
        /// Print one JSON snapshot (a second of telemetry) and exit; needs --json.
        #[arg(long, requires = "json")]
        once: bool,
        /// With --once: the snapshot as JSON (the only form).
        #[arg(long, requires = "once")]
        json: bool,
    },
    /// Kill and freeze either daemon at seeded moments and check the survivor's reaction
    /// (internal; `tools/measure/chaos.sh` runs it).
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
            compare: Some(files),
            ..
        } => match files.as_slice() {
            [a, b] => tools::commands::bench_compare(a, b),
            _ => ExitCode::from(2),
        },
        Command::Bench {
            period_us,
            duration,
            priority,
            out,
            arms: Some(arms),
            kill_plant,
            at,
            ..
        } => tools::bench::arms::command(&tools::bench::arms::ArmsRequest {
            arms,
            duration_s: duration as f64,
            period_us,
            priority,
            out,
            kill_plant: kill_plant.zip(at),
        }),
        Command::Bench {
            period_us,
            duration,
            priority,
            runs,
            out,
            no_cyclictest,
            ..
        } => tools::commands::bench(&tools::bench::BenchRequest {
            period_us,
            duration_s: duration,
            priority,
            runs,
            out,
            skip_cyclictest: no_cyclictest,
            ..Default::default()
        }),
        Command::Up { scenario, arm, out } => {
            tools::service::up::command(scenario, arm.as_deref(), out)
        }
        Command::Down { arm } => tools::service::down::command(&arm),
        Command::Status { zenoh: None, .. } => tools::service::status::command(),
        Command::Status {
            zenoh: Some(e),
            tls,
        } => match tls.files() {
            Ok(t) => tools::fleet::status::command(&e, t.as_ref()),
            Err(code) => code,
        },
        Command::Iox2Config { write, force } => {
            tools::iox2_config::command(write.as_deref(), force)
        }
        Command::Ctl {
            arm,
            request,
            trajectory,
            law,
            zenoh: None,
            ..
        } => tools::service::ctl::command(&arm, &request, trajectory.as_deref(), law.as_deref()),
        Command::Ctl {
            arm,
            request,
            trajectory,
            law,
            zenoh: Some(endpoint),
            tls,
        } => match tls.files() {
            Ok(t) => tools::fleet::ctl::command(&tools::fleet::ctl::RemoteRequest {
                endpoint: &endpoint,
                tls: t.as_ref(),
                target: &arm,
                request: &request,
                trajectory: trajectory.as_deref(),
                law: law.as_deref(),
            }),
            Err(code) => code,
        },
        Command::InstallUnits {
            user,
            dir,
            config_dir,
            bin_dir,
            scenario,
        } => tools::units::command(&tools::units::InstallRequest {
            user,
            dir,
            config_dir,
            bin_dir,
            scenarios: scenario,
        }),
        Command::Bridge {
            listen,
            connect,
            config,
            mode,
            telemetry_hz,
            host,
            remote_control,
            allow_cn,
            tls,
        } => {
            let tls = match tls.files() {
                Ok(t) => t,
                Err(code) => return code,
            };
            let remote_control =
                remote_control.then_some(tools::bridge::remote::RemoteControl { allow_cn });
            tools::bridge::command(&tools::bridge::config::BridgeConfig {
                listen,
                connect,
                config_file: config,
                mode,
                rate: telemetry_hz.unwrap_or(tools::bridge::decimate::DEFAULT_RATE),
                host,
                tls,
                remote_control,
            })
        }
        Command::Soak {
            duration,
            out,
            scenario,
            window,
            sample,
            disk_limit_mib,
        } => tools::soak::command(&tools::soak::SoakRequest {
            duration_s: duration,
            out,
            scenario,
            window_s: window,
            sample_s: sample,
            disk_limit_bytes: disk_limit_mib << 20,
        }),
        Command::Monitor {
            arm,
            once,
            zenoh,
            tls,
            ..
        } => match tls.files() {
            Ok(t) => tools::monitor::command(arm.as_deref(), once, zenoh.as_deref(), t.as_ref()),
            Err(code) => code,
        },
        Command::Chaos { runs, seed, out } => {
            tools::chaos::command(&tools::chaos::ChaosRequest { runs, seed, out })
        }
        Command::Doctor {
            port: Some(port), ..
        } => tools::commands::doctor_port(&port),
        Command::Doctor {
            clean_nodes,
            scenario,
            ..
        } => tools::commands::doctor(clean_nodes, scenario.as_deref()),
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
