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
    /// Run a scenario through the controller and plant-emulator daemons (real time, iceoryx2).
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
    },
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Run {
            scenario,
            duration,
            out,
        } => {
            let req = RunRequest {
                scenario,
                duration_s: duration,
                out,
            };
            match launcher::run(&req) {
                Ok(outcome) => {
                    let dir = outcome.dir.display().to_string();
                    if let Some(s) = &outcome.summary {
                        print!("{}", summary::render(s, &dir));
                    }
                    match outcome.failure {
                        None if outcome.ok => ExitCode::SUCCESS,
                        None => {
                            eprintln!("armloop: the controller wrote no report; see {dir}/controller.log");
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
