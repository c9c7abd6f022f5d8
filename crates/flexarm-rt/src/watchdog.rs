//! The sensor watchdog and the controlled stop.
//!
//! Every tick the watchdog checks the readings: each must be finite and inside its configured
//! range, and the frame's sequence number must change at least every `max_stale_ticks` ticks.
//! The first failure latches a [`Fault`]; the controller then ignores the sensors and ramps its
//! velocity command to zero at a configured rate ([`ControlledStop`]).

use crate::error::{finite, positive, Error};
use crate::real::Real;

/// A sensor channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// The drive potentiometer (hub angle).
    Hub,
    /// The root strain gauge (tip deflection).
    Deflection,
    /// The tip accelerometer.
    Acceleration,
}

/// Why the controller stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The frame's sequence number has not changed for more than the allowed number of ticks.
    Stale {
        /// Consecutive ticks with the same sequence number.
        ticks: u32,
    },
    /// A reading is NaN or infinite.
    NonFinite {
        /// The channel.
        channel: Channel,
    },
    /// A reading is outside its configured range (or an A/D code above 4095).
    OutOfRange {
        /// The channel.
        channel: Channel,
    },
}

/// The valid ranges of the readings and the staleness limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorLimits {
    /// Hub angle range (rad): `hub_min_rad ≤ x ≤ hub_max_rad`.
    pub hub_min_rad: Real,
    /// Upper end of the hub range (rad).
    pub hub_max_rad: Real,
    /// `|δ| ≤ deflection_max_rad`.
    pub deflection_max_rad: Real,
    /// `|ÿ| ≤ acceleration_max_rad_s2`.
    pub acceleration_max_rad_s2: Real,
    /// The most consecutive ticks a sequence number may repeat (0: it must change every tick).
    pub max_stale_ticks: u32,
}

impl SensorLimits {
    /// # Errors
    /// [`Error::NonFinite`], [`Error::NotPositive`] naming the field; [`Error::OutOfRange`]
    /// unless `hub_min_rad < hub_max_rad`.
    pub fn validate(&self) -> Result<(), Error> {
        finite("hub_min_rad", self.hub_min_rad)?;
        finite("hub_max_rad", self.hub_max_rad)?;
        if self.hub_min_rad >= self.hub_max_rad {
            return Err(Error::OutOfRange {
                name: "hub_max_rad",
                expected: "greater than hub_min_rad",
            });
        }
        positive("deflection_max_rad", self.deflection_max_rad)?;
        positive("acceleration_max_rad_s2", self.acceleration_max_rad_s2)?;
        Ok(())
    }
}

/// Tracks the sequence number and checks each frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Watchdog {
    limits: SensorLimits,
    last_sequence: Option<u32>,
    repeats: u32,
}

impl Watchdog {
    /// # Errors
    /// Those of [`SensorLimits::validate`].
    pub fn try_new(limits: SensorLimits) -> Result<Self, Error> {
        limits.validate()?;
        Ok(Self {
            limits,
            last_sequence: None,
            repeats: 0,
        })
    }

    /// Forgets the sequence history.
    pub fn reset(&mut self) {
        self.last_sequence = None;
        self.repeats = 0;
    }

    /// Checks one frame (hub rad, deflection rad, acceleration rad/s², sequence number). The
    /// order of checks is: non-finite, out of range (hub, deflection, acceleration), stale.
    ///
    /// ```
    /// use flexarm_rt::watchdog::{Channel, Fault, SensorLimits, Watchdog};
    /// let mut w = Watchdog::try_new(SensorLimits {
    ///     hub_min_rad: -3.0, hub_max_rad: 3.0, deflection_max_rad: 0.3,
    ///     acceleration_max_rad_s2: 100.0, max_stale_ticks: 1,
    /// }).unwrap();
    /// assert_eq!(w.check(0.0, 0.0, 0.0, 7), None);
    /// assert_eq!(w.check(0.0, 0.0, 0.0, 7), None);          // one repeat allowed
    /// assert_eq!(w.check(0.0, 0.0, 0.0, 7), Some(Fault::Stale { ticks: 2 }));
    /// assert_eq!(w.check(0.0, 0.5, 0.0, 8), Some(Fault::OutOfRange { channel: Channel::Deflection }));
    /// ```
    pub fn check(
        &mut self,
        hub: Real,
        deflection: Real,
        accel: Real,
        sequence: u32,
    ) -> Option<Fault> {
        let l = &self.limits;
        let channels = [
            (Channel::Hub, hub),
            (Channel::Deflection, deflection),
            (Channel::Acceleration, accel),
        ];
        for (channel, v) in channels {
            if !v.is_finite() {
                return Some(Fault::NonFinite { channel });
            }
        }
        if !(hub >= l.hub_min_rad && hub <= l.hub_max_rad) {
            return Some(Fault::OutOfRange {
                channel: Channel::Hub,
            });
        }
        if crate::real::fabs(deflection) > l.deflection_max_rad {
            return Some(Fault::OutOfRange {
                channel: Channel::Deflection,
            });
        }
        if crate::real::fabs(accel) > l.acceleration_max_rad_s2 {
            return Some(Fault::OutOfRange {
                channel: Channel::Acceleration,
            });
        }
        if self.last_sequence == Some(sequence) {
            self.repeats = self.repeats.saturating_add(1);
        } else {
            self.repeats = 0;
            self.last_sequence = Some(sequence);
        }
        if self.repeats > l.max_stale_ticks {
            return Some(Fault::Stale {
                ticks: self.repeats,
            });
        }
        None
    }
}

/// Ramps a velocity to zero at `rate_rad_s2`: `|v|` falls by `rate · T` each tick and stops at
/// exactly 0 (it never changes sign).
///
/// ```
/// use flexarm_rt::watchdog::ControlledStop;
/// let stop = ControlledStop::try_new(10.0, 0.01).unwrap(); // 0.1 rad/s per tick
/// let mut v = 0.25;
/// v = stop.step(v);
/// assert!((v - 0.15).abs() < 1e-15);
/// v = stop.step(stop.step(v));
/// assert_eq!(v, 0.0);
/// assert_eq!(stop.ticks_to_stop(0.25), 3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlledStop {
    decrement: Real,
}

impl ControlledStop {
    /// # Errors
    /// [`Error::NotPositive`] for `stop_rate_rad_s2` or `sample_s`.
    pub fn try_new(rate_rad_s2: Real, sample_s: Real) -> Result<Self, Error> {
        positive("stop_rate_rad_s2", rate_rad_s2)?;
        positive("sample_s", sample_s)?;
        Ok(Self {
            decrement: rate_rad_s2 * sample_s,
        })
    }

    /// One tick of the ramp. A non-finite `v` goes straight to 0.
    #[inline]
    pub fn step(&self, v: Real) -> Real {
        if !v.is_finite() {
            0.0
        } else if v > self.decrement {
            v - self.decrement
        } else if v < -self.decrement {
            v + self.decrement
        } else {
            0.0
        }
    }

    /// How many ticks the ramp takes from `v` to 0: `⌈|v| / (rate T)⌉` (0 for v = 0).
    pub fn ticks_to_stop(&self, v: Real) -> u64 {
        crate::real::ceil(crate::real::fabs(v) / self.decrement) as u64
    }
}
