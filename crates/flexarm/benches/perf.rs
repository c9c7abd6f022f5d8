//! Performance benchmarks (issue 6): `cargo bench -p flexarm --bench perf`.
//! Figures go into docs/performance.md with the machine and versions. The SIMD kernels' benches
//! (the 8-lane steps, the factored response, the sweep beside the lanes) are in
//! `cargo bench -p flexarm-kernels --bench kernels`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flexarm::lti::{Continuous, Discretization, StateSpace};
use flexarm::paper;
use flexarm::scenario::Scenario;
use nalgebra::DMatrix;
use std::hint::black_box;

fn full_state_servo_loop() -> StateSpace<Continuous> {
    let ss = paper::apparatus().servo_loop_ss();
    StateSpace::<Continuous>::new(ss.a, ss.b, DMatrix::identity(4, 4), DMatrix::zeros(4, 1))
        .unwrap()
}

fn discretisation(c: &mut Criterion) {
    let sys = full_state_servo_loop();
    let mut g = c.benchmark_group("discretize");
    g.bench_function("foh_4_states", |b| {
        b.iter(|| black_box(&sys).discretize_foh(0.001).unwrap())
    });
    g.bench_function("zoh_4_states", |b| {
        b.iter(|| {
            black_box(&sys)
                .discretize(0.001, Discretization::Zoh)
                .unwrap()
        })
    });
    g.finish();
}

fn scenario(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    // The paper's spline with the simple correction (Fig. 6), 5 s: discretisation, corrected
    // command, exact simulation and metrics, end to end.
    let s = Scenario::builder()
        .correction(flexarm::feedforward::Correction::Simple)
        .build()
        .unwrap();
    let run = |s: &Scenario| {
        let r = flexarm::run::simulate(s)
            .map(flexarm::run::Simulation::into_response)
            .unwrap();
        flexarm::run::metrics(&r, s).unwrap()
    };
    g.bench_function("fig06_5s_1ms_with_metrics", |b| {
        b.iter(|| run(black_box(&s)))
    });
    let full = s
        .to_builder()
        .command(flexarm::command::Profile::quintic(45f64.to_radians(), 1.75).unwrap())
        .correction(flexarm::feedforward::Correction::Full)
        .build()
        .unwrap();
    g.bench_function("fig08_full_5s_1ms_with_metrics", |b| {
        b.iter(|| run(black_box(&full)))
    });
    // Arm-tip feedback with the paper's double lead (Fig. 11): the closed loop realised from
    // the plant's states, simulated exactly, with metrics.
    let fig11 = {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/fig11-double-lead.toml");
        Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap(), "fig11").unwrap()
    };
    g.bench_function("fig11_double_lead_5s_1ms_with_metrics", |b| {
        b.iter(|| run(black_box(&fig11)))
    });
    // Issue 12: Fig. 8's quintic with the full correction on the paper's beam in 3 modes (the
    // servo and 3 modes: 8 states, the largest fixed-size path), and in 8 modes (18 states, the
    // dynamic path); the beam's modes, shapes and participation are computed in the build.
    let beam = |modes: usize| {
        let text = format!(
            "[arm]\ndamping_ratio = 0.01\n[arm.beam]\nlength_m = 0.743\nwidth_m = 0.0254\n\
             thickness_m = 0.003175\nyoungs_modulus_pa = 68.9e9\ndensity_kg_per_m3 = 2700.0\n\
             payload_kg = 0.56\nmodes = {modes}\n[command]\nprofile = \"quintic\"\n\
             duration_s = 1.75\n[feedforward]\ncorrection = \"full\"\n"
        );
        Scenario::from_toml_str(&text, "beam").unwrap()
    };
    let (beam3, beam8) = (beam(3), beam(8));
    g.bench_function("fig08_full_5s_1ms_beam_3_modes_with_metrics", |b| {
        b.iter(|| run(black_box(&beam3)))
    });
    g.bench_function("fig08_full_5s_1ms_beam_8_modes_with_metrics", |b| {
        b.iter(|| run(black_box(&beam8)))
    });
    g.bench_function("build_beam_3_modes_scenario", |b| {
        b.iter(|| beam(black_box(3)))
    });
    let fine = s.to_builder().step_s(1e-5).build().unwrap();
    g.sample_size(10);
    g.bench_function("fig06_5s_10us_with_metrics", |b| {
        b.iter(|| run(black_box(&fine)))
    });
    g.finish();
}

fn margins(c: &mut Criterion) {
    let mut g = c.benchmark_group("margins");
    for name in [
        "fig10-uncompensated-critical-gain.toml",
        "fig11-double-lead.toml",
        "fig13-pd-forward.toml",
    ] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name);
        let sc = Scenario::from_toml_str(&std::fs::read_to_string(&path).unwrap(), name).unwrap();
        let lp = flexarm::feedback::TipFeedback::new(sc.plant(), sc.feedback().cloned().unwrap())
            .unwrap();
        let total = lp.open_loop().total();
        g.bench_function(format!("crossovers_{name}"), |b| {
            b.iter(|| {
                let l = flexarm::freq::Rooted::new(black_box(&total));
                flexarm::freq::margins::crossovers_default(&l)
            })
        });
        g.bench_function(format!("margins_and_least_phase_{name}"), |b| {
            b.iter(|| {
                let l = flexarm::freq::Rooted::new(black_box(&total));
                flexarm::freq::margins::margins_default(&l)
            })
        });
        g.bench_function(format!("full_analysis_{name}"), |b| {
            b.iter(|| lp.analyze().unwrap())
        });
        g.bench_function(format!("stability_and_critical_gain_{name}"), |b| {
            b.iter(|| flexarm::run::stability(black_box(&sc)).unwrap())
        });
    }
    g.finish();
}

fn sweep(c: &mut Criterion) {
    // 10⁴ paper scenarios (Fig. 6, 5 s at 1 ms) over payload × damping, one thread: the sweep
    // command spreads the same work over all cores.
    let base = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/fig06-spline-simple.toml"),
    )
    .unwrap();
    let spec = flexarm::sweep::SweepSpec::from_toml_str(
        "base = \"fig06\"\n[vary]\n\"arm.mass_kg\" = { from = 0.3, to = 1.2, steps = 100 }\n\"arm.damping_ratio\" = { from = 0.005, to = 0.04, steps = 100 }\n",
        "bench",
    )
    .unwrap();
    let sw = flexarm::sweep::Sweep::new(spec, &base, "fig06").unwrap();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(sw.spec.len() as u64));
    g.bench_function("fig06_10000_combinations_one_thread", |b| {
        b.iter(|| {
            for i in 0..sw.spec.len() {
                let s = sw.scenario(i).unwrap();
                black_box(flexarm::sweep::evaluate(i, &s).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, discretisation, scenario, margins, sweep);
criterion_main!(benches);
