//! Robot kinematics: the exact zero-order-hold step and its linearization.
//!
//! State `s = (x, y, theta)`, control `u = (v, psi)`. The turn rate is `omega = psi` for a
//! unicycle and `omega = v tan(psi) / L` for an Ackermann (bicycle) robot with wheelbase `L`.
//! With `(v, omega)` held for `T0` the robot drives an arc, integrated exactly:
//!
//! `x' = x + v T0 S cos(phi)`, `y' = y + v T0 S sin(phi)`, `theta' = theta + omega T0`,
//! with `phi = theta + omega T0 / 2` and `S = sinc(omega T0 / 2)`.
//!
//! For `T0 -> 0` this reduces to the forward-Euler model of RDA (eqs. 8-10); we linearize the
//! exact map instead, so that the rollout used for verification and the planner's model agree
//! to first order at every `T0`.

use serde::{Deserialize, Serialize};

/// A state `(x, y, theta)`.
pub type State = [f64; 3];
/// A control `(v, psi)`: speed and turn rate (unicycle) or steering angle (Ackermann).
pub type Control = [f64; 2];

/// Which kinematic model the robot follows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Kinematics {
    /// Differential drive: `psi` is the turn rate in rad/s.
    Unicycle,
    /// Car-like: `psi` is the steering angle in rad, `wheelbase` in metres.
    Ackermann {
        /// Distance between the axles, metres.
        wheelbase: f64,
    },
}

/// Box and rate limits of the controls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ControlLimits {
    /// Lowest control `(v, psi)`.
    pub min: Control,
    /// Highest control `(v, psi)`.
    pub max: Control,
    /// Largest change of `(v, psi)` per second (acceleration, turn-rate or steering rate).
    pub rate: Control,
}

impl ControlLimits {
    /// The control one step of `dt` from `u` towards `target`: each component moves by at most
    /// its rate limit (landing on the target when it is within reach, to a relative 1e-9), then
    /// is clamped into the box. Braking, the recovery drives, the escapes and the hindsight
    /// check's continuations all approach their controls this way.
    pub fn step_towards(&self, mut u: Control, target: Control, dt: f64) -> Control {
        for i in 0..2 {
            let step = self.rate[i] * dt;
            let change = target[i] - u[i];
            u[i] = if change.abs() <= step * (1.0 + 1e-9) { target[i] } else { u[i] + step.copysign(change) };
            u[i] = u[i].clamp(self.min[i], self.max[i]);
        }
        u
    }
}

/// The position `(x, y)` of a state.
pub fn position(s: &State) -> crate::model::geometry::Vec2 {
    crate::model::geometry::Vec2::new(s[0], s[1])
}

/// `s_{h+1} ~ A s_h + B u_h + c` around a point `(s*, u*)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// Jacobian with respect to the state (3 x 3, row-major).
    pub a: [[f64; 3]; 3],
    /// Jacobian with respect to the control (3 x 2, row-major).
    pub b: [[f64; 2]; 3],
    /// Affine term `f(s*, u*) - A s* - B u*`.
    pub c: [f64; 3],
}

/// `sinc(z) = sin(z) / z` and its derivative, accurate near zero.
fn sinc_and_derivative(z: f64) -> (f64, f64) {
    if z.abs() < 1e-4 {
        let z2 = z * z;
        (1.0 - z2 / 6.0 + z2 * z2 / 120.0, -z / 3.0 + z * z2 / 30.0)
    } else {
        let (s, c) = z.sin_cos();
        (s / z, (z * c - s) / (z * z))
    }
}

impl Kinematics {
    /// Turn rate `omega(v, psi)` and its partial derivatives `(d omega/dv, d omega/dpsi)`.
    fn turn_rate(&self, u: Control) -> (f64, f64, f64) {
        match *self {
            Kinematics::Unicycle => (u[1], 0.0, 1.0),
            Kinematics::Ackermann { wheelbase } => {
                let t = u[1].tan();
                let c = u[1].cos();
                (u[0] * t / wheelbase, t / wheelbase, u[0] / (wheelbase * c * c))
            }
        }
    }

    /// The exact state after holding `u` for `dt` seconds from `s`.
    pub fn step(&self, s: State, u: Control, dt: f64) -> State {
        let (omega, _, _) = self.turn_rate(u);
        let half = omega * dt / 2.0;
        let (sinc, _) = sinc_and_derivative(half);
        let phi = s[2] + half;
        let arc = u[0] * dt * sinc;
        [s[0] + arc * phi.cos(), s[1] + arc * phi.sin(), s[2] + omega * dt]
    }

    /// Rolls `controls` out from `s0`: returns `H + 1` states, the first being `s0`.
    pub fn rollout(&self, s0: State, controls: &[Control], dt: f64) -> Vec<State> {
        let mut states = Vec::with_capacity(controls.len() + 1);
        let mut s = s0;
        states.push(s);
        for u in controls {
            s = self.step(s, *u, dt);
            states.push(s);
        }
        states
    }

    /// First-order expansion of [`Kinematics::step`] at `(s, u)` (analytic Jacobians).
    pub fn linearize(&self, s: State, u: Control, dt: f64) -> Linearization {
        let (omega, dw_dv, dw_dpsi) = self.turn_rate(u);
        let half = omega * dt / 2.0;
        let (sinc, dsinc) = sinc_and_derivative(half);
        let phi = s[2] + half;
        let (sp, cp) = phi.sin_cos();
        let arc = u[0] * dt * sinc;
        // d(x', y')/d omega at fixed v: arc' = v dt dsinc dt/2, phi' = dt/2.
        let darc_dw = u[0] * dt * dsinc * dt / 2.0;
        let dx_dw = darc_dw * cp - arc * sp * dt / 2.0;
        let dy_dw = darc_dw * sp + arc * cp * dt / 2.0;
        let a = [[1.0, 0.0, -arc * sp], [0.0, 1.0, arc * cp], [0.0, 0.0, 1.0]];
        let b = [
            [dt * sinc * cp + dx_dw * dw_dv, dx_dw * dw_dpsi],
            [dt * sinc * sp + dy_dw * dw_dv, dy_dw * dw_dpsi],
            [dt * dw_dv, dt * dw_dpsi],
        ];
        let f = self.step(s, u, dt);
        let mut c = [0.0; 3];
        for i in 0..3 {
            c[i] = f[i] - (0..3).map(|j| a[i][j] * s[j]).sum::<f64>() - (0..2).map(|j| b[i][j] * u[j]).sum::<f64>();
        }
        Linearization { a, b, c }
    }
}

impl Linearization {
    /// `A s + B u + c`.
    pub fn apply(&self, s: State, u: Control) -> State {
        let mut out = self.c;
        for (i, o) in out.iter_mut().enumerate() {
            *o += (0..3).map(|j| self.a[i][j] * s[j]).sum::<f64>() + (0..2).map(|j| self.b[i][j] * u[j]).sum::<f64>();
        }
        out
    }
}

/// `a - b` wrapped into `(-pi, pi]`.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODELS: [Kinematics; 2] = [Kinematics::Unicycle, Kinematics::Ackermann { wheelbase: 0.6 }];

    #[test]
    fn straight_and_turning_steps_are_exact() {
        let k = Kinematics::Unicycle;
        let s = k.step([1.0, 2.0, 0.0], [1.0, 0.0], 0.5);
        assert!((s[0] - 1.5).abs() < 1e-12 && (s[1] - 2.0).abs() < 1e-12);
        // A full circle of radius v/omega returns to the start.
        let omega = std::f64::consts::TAU / 4.0;
        let end = k.step([0.0, 0.0, 0.3], [2.0, omega], 4.0);
        assert!(end[0].abs() < 1e-12 && end[1].abs() < 1e-12, "{end:?}");
        // A quarter circle of radius 1 from heading 0 ends at (1, 1).
        let q = k.step([0.0, 0.0, 0.0], [1.0, 1.0], std::f64::consts::FRAC_PI_2);
        assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 1.0).abs() < 1e-12, "{q:?}");
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let eps = 1e-6;
        for k in MODELS {
            for &(s, u) in
                &[([0.3, -1.0, 0.7], [0.8, 0.4]), ([0.0, 0.0, -2.0], [0.5, 1e-7]), ([1.0, 1.0, 3.0], [0.0, -0.3])]
            {
                let lin = k.linearize(s, u, 0.2);
                for j in 0..3 {
                    let (mut sp, mut sm) = (s, s);
                    sp[j] += eps;
                    sm[j] -= eps;
                    let (fp, fm) = (k.step(sp, u, 0.2), k.step(sm, u, 0.2));
                    for i in 0..3 {
                        let fd = (fp[i] - fm[i]) / (2.0 * eps);
                        assert!((fd - lin.a[i][j]).abs() < 1e-7, "{k:?} A[{i}][{j}] {fd} vs {}", lin.a[i][j]);
                    }
                }
                for j in 0..2 {
                    let (mut up, mut um) = (u, u);
                    up[j] += eps;
                    um[j] -= eps;
                    let (fp, fm) = (k.step(s, up, 0.2), k.step(s, um, 0.2));
                    for i in 0..3 {
                        let fd = (fp[i] - fm[i]) / (2.0 * eps);
                        assert!((fd - lin.b[i][j]).abs() < 1e-7, "{k:?} B[{i}][{j}] {fd} vs {}", lin.b[i][j]);
                    }
                }
                let f = lin.apply(s, u);
                let exact = k.step(s, u, 0.2);
                for i in 0..3 {
                    assert!((f[i] - exact[i]).abs() < 1e-12);
                }
            }
        }
    }

    /// Worst position error over a 20-step horizon between the linearized dynamics, chained
    /// around a nominal trajectory, and the exact rollout of controls perturbed by `delta`.
    fn horizon_error(k: Kinematics, delta: f64) -> f64 {
        let dt = 0.2;
        let nominal: Vec<Control> = (0..20).map(|h| [0.8, 0.3 * ((h as f64) * 0.3).sin()]).collect();
        let s0 = [0.0, 0.0, 0.2];
        let ref_states = k.rollout(s0, &nominal, dt);
        let perturbed: Vec<Control> =
            nominal.iter().enumerate().map(|(h, u)| [u[0] + delta * (h as f64).cos(), u[1] - delta]).collect();
        let exact = k.rollout(s0, &perturbed, dt);
        let mut lin_state = s0;
        let mut worst: f64 = 0.0;
        for h in 0..20 {
            let lin = k.linearize(ref_states[h], nominal[h], dt);
            lin_state = lin.apply(lin_state, perturbed[h]);
            let e = exact[h + 1];
            worst = worst.max(((lin_state[0] - e[0]).powi(2) + (lin_state[1] - e[1]).powi(2)).sqrt());
        }
        worst
    }

    /// Stated tolerance: with control perturbations of 0.05 (m/s and rad/s, or rad of steering)
    /// held over a 4 s horizon, the linearized prediction stays within 5 cm of the exact rollout
    /// (measured: 2.2 cm unicycle, 4.2 cm Ackermann with L = 0.6 m), and the error is second
    /// order: halving the perturbation divides it by about 4.
    #[test]
    fn linearized_horizon_tracks_exact_rollout() {
        for k in MODELS {
            let (e1, e2) = (horizon_error(k, 0.05), horizon_error(k, 0.025));
            assert!(e1 < 0.05, "{k:?}: linearized horizon error {e1} m");
            let ratio = e1 / e2;
            assert!((3.5..4.5).contains(&ratio), "{k:?}: error ratio {ratio} is not second order");
        }
    }

    #[test]
    fn angle_difference_wraps() {
        assert!((angle_diff(3.1, -3.1) - (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((angle_diff(0.5, 0.2) - 0.3).abs() < 1e-12);
    }
}
