//! Criterion micro-benchmarks of the plant models: one control period of every plant model
//! found in the shipped scenarios (advance the physics one period under a constant torque and
//! sample the sensors), as the driver loop calls it through the `Hardware` trait.
//!
//! Run: `cargo bench -p plant-emulator --bench plants`. Benchmarks only: no test asserts a time.

use criterion::{criterion_group, criterion_main, Criterion};
use hw_driver::{Actuation, Hardware};
use ipc_types::CommandMode;
use plant_emulator::registry;
use scenarios::Scenario;
use std::hint::black_box;
use std::path::Path;

/// Every scenario shipped: the embedded ones, then the TOML files in `scenarios/`.
fn all_scenarios() -> Vec<Scenario> {
    let mut out: Vec<Scenario> = scenarios::BUILTIN_SCENARIOS
        .iter()
        .filter_map(|(name, _)| Scenario::builtin(name).ok())
        .collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.sort();
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
    {
        if let Ok(s) = Scenario::load(p) {
            out.push(s);
        }
    }
    out
}

fn plant_periods(c: &mut Criterion) {
    let mut group = c.benchmark_group("plant_period");
    let mut seen: Vec<String> = Vec::new();
    for s in all_scenarios() {
        // A scenario whose plant cannot be built (validation would say why) is left out.
        let Ok(mut hw) = registry::build(&s) else {
            continue;
        };
        let model = format!("{:?}", hw.model());
        if seen.contains(&model) {
            continue;
        }
        seen.push(model.clone());
        let period_ns = s.timing.period_ns();
        let mut now = 1_000_000_000u64;
        let _ = hw.read(now);
        // The first command mode the model takes (joint torques, motor torques, motor currents,
        // any mode added later); a model that takes none would be timed braked: left out.
        let accepted = (1..=32).filter_map(CommandMode::from_raw).any(|mode| {
            let a = Actuation {
                mode,
                tau: [0.01, -0.005],
                motor: [0.01, -0.01, 0.005, -0.005],
                aux: [0.0; 2],
            };
            hw.write(&a, now).is_ok()
        });
        if !accepted {
            continue;
        }
        group.bench_function(model.as_str(), |b| {
            b.iter(|| {
                now += period_ns;
                black_box(hw.read(black_box(now)))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, plant_periods);
criterion_main!(benches);
