//! Issue 13: `flexarm analyze`'s library work — `cargo bench -p flexarm --bench analyze`.
//! The goal: `run::analyze` on the paper's P-D² loop (Fig. 13) under 0.2 ms. Figures go into
//! docs/performance.md with the machine, its load and the versions.

use criterion::{criterion_group, criterion_main, Criterion};
use flexarm::scenario::Scenario;
use std::hint::black_box;

fn example(name: &str) -> Scenario {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::from_toml_str(&std::fs::read_to_string(&p).unwrap(), name).unwrap()
}

fn analyze(c: &mut Criterion) {
    let pd2 = example("fig13-pd-forward.toml");
    let lead = example("fig11-double-lead.toml");
    let servo = example("fig07-quintic-simple.toml");
    let zv = example("shaping/quintic-zv.toml");
    let board = example("hw-double-lead-board.toml");
    let mut g = c.benchmark_group("analyze");
    g.bench_function("run_analyze_fig13_pd_forward", |b| {
        b.iter(|| flexarm::run::analyze(black_box(&pd2)).unwrap())
    });
    g.bench_function("run_analyze_fig11_double_lead", |b| {
        b.iter(|| flexarm::run::analyze(black_box(&lead)).unwrap())
    });
    g.bench_function("json_scenario_analysis_fig13_pd_forward", |b| {
        b.iter(|| flexarm::json::scenario_analysis(black_box(&pd2)).unwrap())
    });
    g.bench_function("servo_position_fig07_simple", |b| {
        b.iter(|| flexarm::run::analyze_servo_position(black_box(&servo)).unwrap())
    });
    g.bench_function("servo_position_quintic_zv", |b| {
        b.iter(|| flexarm::run::analyze_servo_position(black_box(&zv)).unwrap())
    });
    g.sample_size(10);
    g.bench_function("sampled_analysis_double_lead_board", |b| {
        b.iter(|| flexarm::run::analyze_sampled(black_box(&board)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, analyze);
criterion_main!(benches);
