//! Output saturation and anti-windup.
//!
//! The drive's velocity command is limited (the armature current limit): `u_sat = clamp(u,
//! −u_max, u_max)`. A compensator with slow or integrating states keeps integrating the error
//! while the output is clamped ("windup") and overshoots when it comes out of saturation. The
//! remedy here is *conditional integration* generalised to a state-space compensator: while the
//! output is saturated, a state update is accepted only if it does not push the unsaturated
//! output further past the limit (`sign(u − u_sat) · C (x⁺ − x) ≤ 0`); otherwise the state holds.

use crate::discrete::StateSpace;
use crate::error::{positive, Error};
use crate::real::Real;

/// A symmetric limit `|u| ≤ limit`.
///
/// ```
/// use flexarm_rt::saturation::Saturation;
/// let s = Saturation::try_new(2.0).unwrap();
/// assert_eq!(s.apply(3.5), (2.0, true));
/// assert_eq!(s.apply(-0.5), (-0.5, false));
/// assert_eq!(s.apply(f64::NAN), (0.0, true));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    limit: Real,
}

impl Saturation {
    /// # Errors
    /// [`Error::NotPositive`]/[`Error::NonFinite`] for `limit` (named `velocity_limit_rad_s`).
    pub fn try_new(limit: Real) -> Result<Self, Error> {
        positive("velocity_limit_rad_s", limit)?;
        Ok(Self { limit })
    }

    /// The limit.
    pub fn limit(&self) -> Real {
        self.limit
    }

    /// The clamped value and whether it was clamped. NaN maps to 0 (flagged): a saturated
    /// output is never outside `[−limit, limit]`.
    #[inline]
    pub fn apply(&self, u: Real) -> (Real, bool) {
        if u.is_nan() {
            (0.0, true)
        } else if u > self.limit {
            (self.limit, true)
        } else if u < -self.limit {
            (-self.limit, true)
        } else {
            (u, false)
        }
    }
}

/// What to do with a compensator's state while the output is saturated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AntiWindup {
    /// Nothing: the state is always updated.
    None,
    /// Conditional integration: hold the state when the update would drive the output further
    /// into saturation.
    Clamp,
}

/// One step of a compensator `C(z)` (SISO state space) followed by gain `gain` and the
/// saturation, with anti-windup. Returns `(u_sat, saturated)`; `x` is advanced according to
/// the policy.
///
/// ```
/// use flexarm_rt::discrete::StateSpace;
/// use flexarm_rt::saturation::{saturated_step, AntiWindup, Saturation};
/// // A discrete integrator y = x, x⁺ = x + e: with Clamp it never winds up past the limit.
/// let ss = StateSpace::<1, 1>::try_new([[1.0]], [[1.0]], [1.0], [0.0]).unwrap();
/// let sat = Saturation::try_new(1.0).unwrap();
/// let mut x = [0.0];
/// for _ in 0..100 {
///     saturated_step(&ss, &mut x, 1.0, 1.0, &sat, AntiWindup::Clamp);
/// }
/// assert_eq!(x[0], 2.0); // rises to 1 (not saturated), then 2 (saturated), then holds
/// ```
pub fn saturated_step<const N: usize>(
    ss: &StateSpace<N, 1>,
    x: &mut [Real; N],
    e: Real,
    gain: Real,
    sat: &Saturation,
    policy: AntiWindup,
) -> (Real, bool) {
    let u = gain * ss.output(x, &[e]);
    let (us, saturated) = sat.apply(u);
    let mut next = [0.0; N];
    ss.next_state(x, &[e], &mut next);
    let accept = match policy {
        AntiWindup::None => true,
        AntiWindup::Clamp => {
            if !saturated {
                true
            } else {
                let mut dx = [0.0; N];
                for i in 0..N {
                    dx[i] = next[i] - x[i];
                }
                let push = gain * ss.output_of_state(&dx) * (u - us);
                // Reject NaN updates too (`push` is NaN then, and NaN <= 0 is false).
                push <= 0.0
            }
        }
    };
    let finite = next.iter().all(|v| v.is_finite());
    if accept && finite {
        *x = next;
    }
    (us, saturated)
}
