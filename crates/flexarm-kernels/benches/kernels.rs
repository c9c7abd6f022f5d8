//! The SIMD kernels' benchmarks (moved from `flexarm`'s `perf` bench, issue 22):
//! `cargo bench -p flexarm-kernels --bench kernels`. Figures go into docs/performance.md.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flexarm::lti::{Continuous, StateSpace};
use flexarm::paper;
use flexarm_kernels::batch::{Lane, Lanes4};
use flexarm_kernels::fast::Factored;
use nalgebra::{DMatrix, Vector4};
use std::hint::black_box;

fn full_state_servo_loop() -> StateSpace<Continuous> {
    let ss = paper::apparatus().servo_loop_ss();
    StateSpace::<Continuous>::new(ss.a, ss.b, DMatrix::identity(4, 4), DMatrix::zeros(4, 1))
        .unwrap()
}

fn step(c: &mut Criterion) {
    let foh = full_state_servo_loop().discretize_foh(0.001).unwrap();
    let phi = nalgebra::Matrix4::from_iterator(foh.phi.iter().copied());
    let gb = Vector4::from_iterator(foh.gamma_begin.iter().copied());
    let ge = Vector4::from_iterator(foh.gamma_end.iter().copied());
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(5000));
    g.bench_function("scalar_5000_steps", |b| {
        b.iter(|| {
            let mut x = Vector4::zeros();
            for k in 0..5000 {
                let u = k as f64 * 1e-3;
                x = phi * x + gb * u + ge * (u + 1e-3);
            }
            black_box(x)
        })
    });
    let lanes = Lanes4::<2>::new(&vec![foh.clone(); 8]).unwrap();
    g.throughput(Throughput::Elements(5000 * 8));
    g.bench_function("lanes8_5000_steps", |b| {
        b.iter(|| {
            lanes.run(
                [[Lane::ZERO; 2]; 4],
                5000,
                |k, ub, ue| {
                    ub.fill(Lane::splat(k as f64 * 1e-3));
                    ue.fill(Lane::splat((k + 1) as f64 * 1e-3));
                },
                |_, x| {
                    black_box(x);
                },
            )
        })
    });
    g.finish();
}

fn frequency(c: &mut Criterion) {
    let mut g = c.benchmark_group("frequency");
    let factors = paper::apparatus().open_loop_factors();
    for n in [10_000usize, 100_000] {
        let omega: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / (n - 1) as f64))
            .collect();
        let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("open_loop_response_{n}"), |b| {
            b.iter(|| {
                let f = Factored::from_factors(black_box(&factors)).unwrap();
                f.eval_into(&omega, &mut re, &mut im).unwrap();
            })
        });
    }
    g.finish();
}

/// Issue 22 "near the limit": in one run, a paper scenario's sweep combination (made, validated,
/// simulated 5 s at 1 ms with its metrics) by the typed path and by the text path, beside 8
/// simulations of the same 5001 steps in the 8-lane kernel. Per element: one scenario.
fn near_limit(c: &mut Criterion) {
    let base = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/fig06-spline-simple.toml"),
    )
    .unwrap();
    let spec = flexarm::sweep::SweepSpec::from_toml_str(
        "base = \"fig06\"\n[vary]\n\"arm.mass_kg\" = { from = 0.3, to = 1.2, steps = 10 }\n\"arm.damping_ratio\" = { from = 0.005, to = 0.04, steps = 10 }\n",
        "bench",
    )
    .unwrap();
    let sw = flexarm::sweep::Sweep::new(spec, &base, "fig06").unwrap();
    assert!(sw.is_typed());
    let n = sw.spec.len();
    let mut g = c.benchmark_group("near_limit");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("typed_combination_with_metrics", |b| {
        b.iter(|| {
            for i in 0..n {
                black_box(sw.evaluate(i).unwrap());
            }
        })
    });
    g.bench_function("text_combination_with_metrics", |b| {
        b.iter(|| {
            for i in 0..n {
                let s = sw.text_scenario(i).unwrap();
                black_box(flexarm::sweep::evaluate(i, &s).unwrap());
            }
        })
    });
    g.bench_function("typed_combination_only", |b| {
        b.iter(|| {
            for i in 0..n {
                black_box(sw.scenario(i).unwrap());
            }
        })
    });
    let foh = full_state_servo_loop().discretize_foh(0.001).unwrap();
    let lanes = Lanes4::<2>::new(&vec![foh.clone(); 8]).unwrap();
    g.throughput(Throughput::Elements(8));
    g.bench_function("lanes8_5001_steps", |b| {
        b.iter(|| {
            lanes.run(
                [[Lane::ZERO; 2]; 4],
                5001,
                |k, ub, ue| {
                    ub.fill(Lane::splat(k as f64 * 1e-3));
                    ue.fill(Lane::splat((k + 1) as f64 * 1e-3));
                },
                |_, x| {
                    black_box(x);
                },
            )
        })
    });
    g.finish();
}

criterion_group!(benches, step, frequency, near_limit);
criterion_main!(benches);
