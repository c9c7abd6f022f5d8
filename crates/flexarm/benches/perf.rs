//! Performance benchmarks (issue 6): `cargo bench -p flexarm --bench perf`.
//! Figures go into docs/performance.md with the machine and versions.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flexarm::batch::{Lane, Lanes4};
use flexarm::lti::{Continuous, Discretization, StateSpace};
use flexarm::samples;
use flexarm::scenario::Scenario;
use nalgebra::{DMatrix, Vector4};
use std::hint::black_box;

fn full_state_servo_loop() -> StateSpace<Continuous> {
    let ss = samples::paper_apparatus().servo_loop_ss();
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
    let s = Scenario::paper_default();
    g.bench_function("paper_spline_5s_1ms", |b| {
        b.iter(|| flexarm::sim::simulate(black_box(&s)).unwrap())
    });
    let mut fine = s.clone();
    fine.simulation.step_s = 1e-5;
    g.sample_size(10);
    g.bench_function("paper_spline_5s_10us", |b| {
        b.iter(|| flexarm::sim::simulate(black_box(&fine)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, step, discretisation, scenario);
criterion_main!(benches);
