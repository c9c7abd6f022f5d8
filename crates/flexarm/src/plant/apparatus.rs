use super::{Arm, Servo};
use crate::lti::{Continuous, StateSpace, Tf};
use nalgebra::{DMatrix, Matrix4, Vector4};

/// The state order shared by every simulation of the apparatus: `[x, ẋ, y, ẏ]` — servo
/// position and velocity, arm-tip position and velocity (rad, rad/s).
#[derive(Clone, Copy, Debug)]
pub struct ServoLoopState;

impl ServoLoopState {
    /// Index of the servo position x.
    pub const X: usize = 0;
    /// Index of the servo velocity ẋ.
    pub const X_DOT: usize = 1;
    /// Index of the arm-tip position y.
    pub const Y: usize = 2;
    /// Index of the arm-tip velocity ẏ.
    pub const Y_DOT: usize = 3;
}

/// The servo and the arm together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Apparatus {
    /// The velocity drive and its position loop.
    pub servo: Servo,
    /// The arm's first mode.
    pub arm: Arm,
}

impl Apparatus {
    /// The arm's equation of motion as a row: `ÿ = ω_a²(x − y) + 2ζ_aω_a(ẋ − ẏ)` in the state
    /// order `[x, ẋ, y, ẏ]`.
    pub fn arm_acceleration_row(&self) -> [f64; 4] {
        let w = self.arm.omega_a_rad_s();
        let z = self.arm.damping_ratio();
        let (k, c) = (w * w, 2.0 * z * w);
        [k, c, -k, -c]
    }

    /// The velocity drive as a row: `ẍ = (u − ẋ)/τ_d`: returns `(row over the state, input weight)`.
    pub fn drive_acceleration_row(&self) -> ([f64; 4], f64) {
        let t = self.servo.time_constant_s();
        ([0.0, -1.0 / t, 0.0, 0.0], 1.0 / t)
    }

    /// Servo-position feedback (Eq. 11) as `ẋ = A x + B u` with state `[x, ẋ, y, ẏ]` and input
    /// the position command sent to the servo (rad):
    /// `ẍ = (G(u − x) − ẋ)/τ_d`, `ÿ = ω_a²(x − y) + 2ζ_aω_a(ẋ − ẏ)`.
    pub fn servo_loop_matrices(&self) -> (Matrix4<f64>, Vector4<f64>) {
        let t = self.servo.time_constant_s();
        let g = self.servo.gain_per_s();
        let r = self.arm_acceleration_row();
        let a = Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0, //
            -g / t,
            -1.0 / t,
            0.0,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            r[0],
            r[1],
            r[2],
            r[3],
        );
        let b = Vector4::new(0.0, g / t, 0.0, 0.0);
        (a, b)
    }

    /// Servo-position feedback as a state-space system with outputs `[x, y]`.
    pub fn servo_loop_ss(&self) -> StateSpace<Continuous> {
        let (a, b) = self.servo_loop_matrices();
        let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        StateSpace::<Continuous>::new(
            DMatrix::from_column_slice(4, 4, a.as_slice()),
            DMatrix::from_column_slice(4, 1, b.as_slice()),
            c,
            DMatrix::zeros(2, 1),
        )
        .expect("the apparatus matrices have consistent shapes and finite entries")
    }

    /// The velocity-servo plant used with arm-tip feedback, `τ_d ẍ + ẋ = u`, with the arm, as
    /// `ẋ = A x + B u` (state `[x, ẋ, y, ẏ]`, input the velocity command u in rad/s).
    pub fn velocity_plant_matrices(&self) -> (Matrix4<f64>, Vector4<f64>) {
        let (drive, bu) = self.drive_acceleration_row();
        let r = self.arm_acceleration_row();
        let a = Matrix4::new(
            0.0, 1.0, 0.0, 0.0, //
            drive[0], drive[1], drive[2], drive[3], //
            0.0, 0.0, 0.0, 1.0, //
            r[0], r[1], r[2], r[3],
        );
        (a, Vector4::new(0.0, bu, 0.0, 0.0))
    }

    /// Eq. 11: `Y/Y_c = [ω_d²/(s² + 2ζ_dω_d s + ω_d²)]·F(s)`.
    pub fn servo_loop_tf(&self) -> Tf {
        self.servo.position_loop_tf().series(&self.arm.tf())
    }

    /// The four factors of the tip-feedback open loop (Eq. 17) for loop gain `G`:
    /// (a) `G/(1 + τ_d s)`, (b) `1/s`, (c) `ω_a²/(s² + 2ζ_aω_a s + ω_a²)`, (d) `1 + 2(ζ_a/ω_a)s`.
    pub fn open_loop_factors(&self) -> [Tf; 4] {
        let t = self.servo.time_constant_s();
        let g = self.servo.gain_per_s();
        [
            Tf::new(vec![g], vec![1.0, t]).expect("valid"),
            Tf::new(vec![1.0], vec![0.0, 1.0]).expect("valid"),
            self.arm.resonance_tf(),
            self.arm.lead_tf(),
        ]
    }

    /// The uncompensated open loop of Eq. 17, the product of its four factors.
    pub fn open_loop_tf(&self) -> Tf {
        let [a, b, c, d] = self.open_loop_factors();
        a.series(&b).series(&c).series(&d)
    }
}

#[cfg(test)]
mod tests {
    use crate::paper;

    #[test]
    fn state_space_matches_eq11() {
        let app = paper::apparatus();
        let ss = app.servo_loop_ss();
        let tf = app.servo_loop_tf();
        for w in [0.1, 1.0, 7.42, 50.0, 400.0] {
            let a = ss.freq_response(w, 1, 0);
            let b = tf.freq_response(w);
            assert!((a - b).norm() < 1e-10 * b.norm(), "w={w}");
        }
        let dc = ss.dc_gain().unwrap();
        assert!((dc[(0, 0)] - 1.0).abs() < 1e-12 && (dc[(1, 0)] - 1.0).abs() < 1e-12);
    }
}
