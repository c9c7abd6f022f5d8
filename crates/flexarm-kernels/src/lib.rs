//! Benchmarked kernels beside the `flexarm` library (issue 10, item 7: they earn their place in
//! the benchmarks, not in the product). `batch::Lanes4` steps many 4-state FOH simulations side
//! by side in SIMD lanes; `fast::Factored` is the factored frequency response with the vector
//! width chosen at run time by `pulp` (AVX-512/AVX2/scalar, the same bits on each). Neither is
//! called by the library, the CLI or a sweep: the sweep runs the exact scalar engine, which is
//! fast enough (docs/performance.md), and the plots use `flexarm::freq::response`'s adaptive grid.
//! They are measured in `crates/flexarm/benches/perf.rs` and `bench/compare`.
#![forbid(unsafe_code)]

pub mod batch;
pub mod fast;
