//! Every size limit of the library, in one leaf module: what a scenario, a sweep or a run may
//! ask for. Each is checked where input enters (the scenario and sweep parsers, the builders),
//! with a located error, and again by the engines that rely on it.

/// The most simulation intervals a scenario may ask for (`round(duration_s/step_s)`): 2·10⁶,
/// e.g. 2000 s at 1 ms, which keeps one run's memory to a few hundred MB.
pub const MAX_INTERVALS: usize = 2_000_000;

/// The most plant substeps one sampled-data run may take, ticks × substeps per tick: 2·10⁸, the
/// default 10 µs substep over a 2000 s run, a few seconds of work (a substep costs tens of ns).
/// A tiny `substep_s` (or a long run with a nonlinear drive) is rejected rather than run for
/// hours — or, with `substep_s` ≪ the tick, practically forever.
pub const MAX_SUBSTEPS: usize = 200_000_000;

/// The most bits a converter may have (beyond this an `f64` mantissa no longer resolves every
/// code of a large range, and nothing physical has more).
pub const MAX_BITS: u32 = 32;

/// The most combinations a sweep may have (10⁷).
pub const MAX_COMBINATIONS: usize = 10_000_000;

/// The largest order of a custom forward compensator the digital controller carries (its
/// state is a fixed `[f64; MAX_FORWARD_ORDER]`; a lower order is padded with inert states at
/// `z = 0` that neither the input nor the output sees).
pub const MAX_FORWARD_ORDER: usize = 4;
