//! Criterion micro-benchmarks of the controller's plain code: one `step` of every control law
//! (one per law found in the shipped scenarios: a new law with a scenario is benchmarked without
//! a new line here), and one whole `ControllerCycle::step` without IPC.
//!
//! Run: `cargo bench -p controller --bench control`. Benchmarks only: no test asserts a time.

use arm_model::Vec2;
use armloop_rt::EventLog;
use controller::laws::{registry, LawContext};
use controller::ControllerCycle;
use criterion::{criterion_group, criterion_main, Criterion};
use ipc_types::SensorFrame;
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

fn law_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("law_step");
    let mut seen: Vec<&'static str> = Vec::new();
    let mut events = EventLog::with_capacity(1024);
    for s in all_scenarios() {
        let dt = s.timing.period_ns() as f64 * 1e-9;
        let t = 0.5 * s.timing.duration_s.unwrap_or(1.0);
        let Some((mut law, m, reference)) = registry::probe(&s, t, Vec2::new(0.1, -0.2)) else {
            continue;
        };
        if seen.contains(&law.name()) {
            continue;
        }
        seen.push(law.name());
        group.bench_function(law.name(), |b| {
            b.iter(|| {
                let mut ctx = LawContext::new(0, &mut events);
                black_box(law.step(black_box(&m), reference.as_ref(), dt, &mut ctx))
            })
        });
    }
    group.finish();
}

fn whole_cycle(c: &mut Criterion) {
    let Ok(s) = Scenario::builtin(scenarios::DEFAULT_SCENARIO) else {
        return;
    };
    let Ok(mut cycle) = ControllerCycle::from_scenario(&s) else {
        return;
    };
    let period_ns = s.timing.period_ns();
    let mut events = EventLog::with_capacity(1024);
    let mut frame = SensorFrame::zeroed();
    frame.q = s.plant.initial_q;
    let mut k = 0u64;
    // An ideal plant that follows the joint reference, so the cycle runs the law (a frozen
    // plant would trip the tracking limit and time the braking path instead).
    c.bench_function("controller_cycle_step_no_ipc", |b| {
        b.iter(|| {
            k += 1;
            let now = 1_000_000_000 + k * period_ns;
            frame.header.sequence = k;
            frame.header.sample_time_ns = now;
            frame.header.publish_time_ns = now;
            let t_s = k as f64 * period_ns as f64 * 1e-9;
            let out = cycle.step(t_s, now + 1_000, Some(black_box(&frame)), &mut events);
            frame.q = [out.q_ref[0], out.q_ref[1]];
            black_box(out)
        })
    });
    let enabled = events.events().is_empty();
    assert!(
        enabled,
        "the benchmarked cycle latched a fault: {:?}",
        events.events().first()
    );
}

criterion_group!(benches, law_steps, whole_cycle);
criterion_main!(benches);
