//! The kernels' stepping loops do not allocate (moved from `flexarm`'s integration tests,
//! issue 22): measured with a counting allocator around the loops.

use flexarm::lti::{Continuous, StateSpace};
use flexarm::paper;
use flexarm_kernels::batch::{Lane, Lanes4};
use flexarm_kernels::fast::Factored;
use nalgebra::DMatrix;

fn assert_no_alloc(what: &str, f: impl FnOnce()) {
    let info = allocation_counter::measure(f);
    assert_eq!(
        info.count_total, 0,
        "{what} allocated {} times",
        info.count_total
    );
}

#[test]
fn the_batched_lanes_do_not_allocate() {
    let ss = paper::apparatus().servo_loop_ss();
    let foh =
        StateSpace::<Continuous>::new(ss.a, ss.b, DMatrix::identity(4, 4), DMatrix::zeros(4, 1))
            .unwrap()
            .discretize_foh(0.001)
            .unwrap();
    let lanes = Lanes4::<2>::new(&vec![foh; 8]).unwrap();
    let mut sum = 0.0;
    assert_no_alloc("Lanes4::run", || {
        let x = lanes.run(
            [[Lane::ZERO; 2]; 4],
            5000,
            |k, ub, ue| {
                ub.fill(Lane::splat(k as f64));
                ue.fill(Lane::splat(k as f64 + 1.0));
            },
            |_, x| sum += x[2][0].to_array()[0],
        );
        sum += x[0][0].to_array()[0];
    });
    assert!(sum.is_finite());
}

#[test]
fn the_frequency_response_does_not_allocate() {
    let f = Factored::from_factors(&paper::apparatus().open_loop_factors()).unwrap();
    let omega: Vec<f64> = (1..=10_000).map(|i| i as f64 * 0.1).collect();
    let (mut re, mut im) = (vec![0.0; omega.len()], vec![0.0; omega.len()]);
    // The evaluation plan is a few small vectors built once per call, not per frequency: the
    // count must not grow with the number of frequencies.
    let few = allocation_counter::measure(|| f.eval_into(&omega[..8], &mut re, &mut im).unwrap());
    let many = allocation_counter::measure(|| f.eval_into(&omega, &mut re, &mut im).unwrap());
    assert_eq!(few.count_total, many.count_total);
}
