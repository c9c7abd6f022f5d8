//! Reproducible Gaussian sensor noise: xoshiro256++ seeded by SplitMix64, normal deviates by the
//! Box–Muller transform. Written here (not taken from a crate) so that the same `seed` gives the
//! same run, bit for bit, on every platform and with every dependency version.
//!
//! * **SplitMix64** (Steele, Lea & Flood 2014) expands a 64-bit seed into the 256-bit state:
//!   `z += 0x9E3779B97F4A7C15; z = (z ^ z>>30)·0xBF58476D1CE4E5B9; z = (z ^ z>>27)·0x94D049BB133111EB;
//!   z ^ z>>31`.
//! * **xoshiro256++** (Blackman & Vigna 2019): output `rotl(s0 + s3, 23) + s0`, period 2²⁵⁶ − 1.
//! * A uniform deviate in `(0, 1]` is `((x >> 11) + 1) · 2⁻⁵³` (53 random bits, never 0).
//! * **Box–Muller**: `z₀ = √(−2 ln u₁) cos(2π u₂)`, `z₁ = √(−2 ln u₁) sin(2π u₂)` are independent
//!   standard normal; both are used (the second is kept for the next call).

/// SplitMix64: one step (returns the output, advances `state`).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The xoshiro256++ generator.
///
/// ```
/// use flexarm::sampled::Xoshiro256;
/// let mut a = Xoshiro256::seed_from(42);
/// let mut b = Xoshiro256::seed_from(42);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.next_open01();
/// assert!(u > 0.0 && u <= 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Xoshiro256 {
    s: [u64; 4],
}

impl Xoshiro256 {
    /// The generator whose state is four SplitMix64 outputs from `seed` (never all zero).
    pub fn seed_from(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Self { s }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform deviate in `(0, 1]`: `((x >> 11) + 1)·2⁻⁵³`.
    pub fn next_open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// A stream of independent normal deviates with standard deviation `sigma` (in the channel's
/// units), by Box–Muller on [`Xoshiro256`].
///
/// ```
/// use flexarm::sampled::GaussianNoise;
/// let mut n = GaussianNoise::new(7, 2.0);
/// let xs: Vec<f64> = (0..20_000).map(|_| n.sample()).collect();
/// let mean = xs.iter().sum::<f64>() / xs.len() as f64;
/// let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
/// assert!(mean.abs() < 0.05 && (var.sqrt() - 2.0).abs() < 0.05);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianNoise {
    rng: Xoshiro256,
    sigma: f64,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A stream seeded by `seed` with standard deviation `sigma` (`sigma = 0` gives zeros and
    /// draws nothing).
    pub fn new(seed: u64, sigma: f64) -> Self {
        Self {
            rng: Xoshiro256::seed_from(seed),
            sigma,
            spare: None,
        }
    }

    /// The next deviate `σ·z`, `z ~ N(0, 1)`.
    #[inline]
    pub fn sample(&mut self) -> f64 {
        if self.sigma == 0.0 {
            return 0.0;
        }
        if let Some(z) = self.spare.take() {
            return self.sigma * z;
        }
        let u1 = self.rng.next_open01();
        let u2 = self.rng.next_open01();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        self.sigma * r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference outputs of xoshiro256++ for the state s = [1, 2, 3, 4]: the test vector of
    /// the `rand_xoshiro` crate (taken from the authors' C implementation), re-checked by a
    /// Python transcription of the algorithm.
    #[test]
    fn xoshiro_reference_values() {
        let mut g = Xoshiro256 { s: [1, 2, 3, 4] };
        assert_eq!(g.next_u64(), 41_943_041);
        assert_eq!(g.next_u64(), 58_720_359);
        assert_eq!(g.next_u64(), 3_588_806_011_781_223);
    }

    /// SplitMix64 from seed 1234567: the first output of the `rand_xoshiro` crate's test vector.
    #[test]
    fn splitmix_reference_value() {
        let mut s = 1_234_567u64;
        assert_eq!(splitmix64(&mut s), 6_457_827_717_110_365_317);
    }
}
