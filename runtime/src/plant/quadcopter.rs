//! The nonlinear quadcopter of the paper (eq. 1-2, Table 1), driven by four motor voltages.
//!
//! State (12): `[theta, phi, psi, x, y, z, theta', phi', psi', x', y', z']` (theta pitch about x,
//! phi roll about y, psi yaw). Input (4): the motor voltages `V1..V4`.
//!
//! Motor thrust `f_i = gf (a V_i - b)` (a in gram-force per volt, b in gram-force, gf newton per
//! gram-force), the paper's affine law; optionally (`thrust_clip`) clipped at zero, so that a
//! propeller below its dead band gives no thrust instead of pulling. The clip is off by default:
//! the linear MPC predicts with the affine law, and a clipped plant brakes less than predicted
//! when a voltage reaches 0 V (a 5 m step then tilts 0.007 rad past the angle limit).
//! With `f = f1 + f2 + f3 + f4`, `tau_theta = (f2 - f4) l`, `tau_phi = (f3 - f1) l`:
//!
//! - `x'' = (-f sin(theta) - beta x') / m`
//! - `y'' = ( f cos(theta) sin(phi) - beta y') / m`
//! - `z'' = -g + (f cos(theta) cos(phi) - beta z') / m`
//! - `theta'' = tau_theta / Ixx`, `phi'' = tau_phi / Iyy`, `psi'' = l (-f1 + f2 - f3 + f4) / Izz`
#![allow(non_snake_case)]

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Number of plant states.
pub const NX: usize = 12;
/// Number of plant inputs (motor voltages).
pub const NU: usize = 4;

/// Plant state `[theta, phi, psi, x, y, z, theta', phi', psi', x', y', z']`.
pub type QuadState = SVector<f64, NX>;
/// Motor voltages `[V1, V2, V3, V4]`.
pub type QuadInput = SVector<f64, NU>;

/// Index of each state in [`QuadState`].
pub mod idx {
    /// Pitch angle theta (rad).
    pub const THETA: usize = 0;
    /// Roll angle phi (rad).
    pub const PHI: usize = 1;
    /// Yaw angle psi (rad).
    pub const PSI: usize = 2;
    /// Position x (m).
    pub const X: usize = 3;
    /// Position y (m).
    pub const Y: usize = 4;
    /// Altitude z (m).
    pub const Z: usize = 5;
    /// Pitch rate (rad/s).
    pub const DTHETA: usize = 6;
    /// Roll rate (rad/s).
    pub const DPHI: usize = 7;
    /// Yaw rate (rad/s).
    pub const DPSI: usize = 8;
    /// Velocity x' (m/s).
    pub const DX: usize = 9;
    /// Velocity y' (m/s).
    pub const DY: usize = 10;
    /// Velocity z' (m/s).
    pub const DZ: usize = 11;
}

/// Physical parameters of one vehicle (paper Table 1 and the thrust law), the `[vehicle]` table
/// of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuadParams {
    /// Mass m (kg).
    pub mass: f64,
    /// Arm length l (m).
    pub arm_length: f64,
    /// Linear damping beta (N s/m).
    pub drag: f64,
    /// Moment of inertia Ixx (N m s^2).
    pub ixx: f64,
    /// Moment of inertia Iyy (N m s^2).
    pub iyy: f64,
    /// Moment of inertia Izz (N m s^2).
    pub izz: f64,
    /// Gravity g (m/s^2).
    pub gravity: f64,
    /// Thrust slope a in `f_i = gf (a V_i - b)` (gram-force per volt).
    pub thrust_slope: f64,
    /// Thrust offset b in `f_i = gf (a V_i - b)` (gram-force).
    pub thrust_offset: f64,
    /// Newton per gram-force gf in `f_i = gf (a V_i - b)`.
    pub gram_force: f64,
    /// Clip each motor's thrust at zero (below the dead band `V < b / a`).
    pub thrust_clip: bool,
}

impl Default for QuadParams {
    fn default() -> Self {
        QuadParams {
            mass: 0.408,
            arm_length: 0.136,
            drag: 0.2,
            ixx: 0.0047,
            iyy: 0.0047,
            izz: 0.0089,
            gravity: 9.81,
            thrust_slope: 22.5,
            thrust_offset: 9.7,
            gram_force: 0.00981,
            thrust_clip: false,
        }
    }
}

/// A vehicle parameter that [`QuadParams::validate`] refused: NaN, infinite, or not positive
/// (`drag` and `thrust_offset` may be zero).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("vehicle.{field} = {value} must be finite and positive")]
pub struct VehicleError {
    /// The field of [`QuadParams`] (`mass`, `arm_length`, ...).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
}

impl QuadParams {
    /// Check that every parameter is finite and positive; the message names the first bad one.
    pub fn validate(&self) -> Result<(), VehicleError> {
        let named = [
            ("mass", self.mass),
            ("arm_length", self.arm_length),
            ("drag", self.drag),
            ("ixx", self.ixx),
            ("iyy", self.iyy),
            ("izz", self.izz),
            ("gravity", self.gravity),
            ("thrust_slope", self.thrust_slope),
            ("thrust_offset", self.thrust_offset),
            ("gram_force", self.gram_force),
        ];
        for (name, v) in named {
            // drag and thrust_offset may be zero; the rest must be positive
            let ok = if name == "drag" || name == "thrust_offset" {
                v.is_finite() && v >= 0.0
            } else {
                v.is_finite() && v > 0.0
            };
            if !ok {
                return Err(VehicleError {
                    field: name,
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Thrust of one motor (N) at voltage `v` (clipped at zero with `thrust_clip`).
    #[inline]
    pub fn thrust(&self, v: f64) -> f64 {
        let f = self.gram_force * (self.thrust_slope * v - self.thrust_offset);
        if self.thrust_clip {
            f.max(0.0)
        } else {
            f
        }
    }

    /// The voltage at which a motor gives no thrust, `b / a`.
    pub fn dead_band_voltage(&self) -> f64 {
        self.thrust_offset / self.thrust_slope
    }

    /// The voltage at which a motor gives `fraction` times its thrust at `v` (the thrust is
    /// affine in the voltage, and the clip at zero commutes with a positive factor): a weakened
    /// motor is flown on the same dynamics by applying this voltage instead of `v`.
    pub fn weakened_voltage(&self, v: f64, fraction: f64) -> f64 {
        fraction * v + (1.0 - fraction) * self.dead_band_voltage()
    }

    /// Derivative of the (unclipped) thrust with respect to the voltage (N/V).
    #[inline]
    pub fn thrust_gain(&self) -> f64 {
        self.gram_force * self.thrust_slope
    }

    /// Hover voltage: every motor gives `m g / 4`, `V = (m g / 4 / gf + b) / a`.
    pub fn hover_voltage(&self) -> f64 {
        (self.mass * self.gravity / 4.0 / self.gram_force + self.thrust_offset) / self.thrust_slope
    }

    /// The continuous dynamics `x' = f(x, V)`.
    pub fn deriv(&self, s: &QuadState, v: &QuadInput) -> QuadState {
        let f1 = self.thrust(v[0]);
        let f2 = self.thrust(v[1]);
        let f3 = self.thrust(v[2]);
        let f4 = self.thrust(v[3]);
        let f = f1 + f2 + f3 + f4;
        let (st, ct) = s[idx::THETA].sin_cos();
        let (sp, cp) = s[idx::PHI].sin_cos();
        let m = self.mass;
        let l = self.arm_length;
        let mut d = QuadState::zeros();
        for i in 0..6 {
            d[i] = s[i + 6];
        }
        d[idx::DTHETA] = (f2 - f4) * l / self.ixx;
        d[idx::DPHI] = (f3 - f1) * l / self.iyy;
        d[idx::DPSI] = l * (-f1 + f2 - f3 + f4) / self.izz;
        d[idx::DX] = (-f * st - self.drag * s[idx::DX]) / m;
        d[idx::DY] = (f * ct * sp - self.drag * s[idx::DY]) / m;
        d[idx::DZ] = -self.gravity + (f * ct * cp - self.drag * s[idx::DZ]) / m;
        d
    }

    /// Analytic Jacobians `(df/dx, df/dV)` of [`QuadParams::deriv`] at `(s, v)` (of the affine
    /// thrust law; with `thrust_clip` valid where every `f_i > 0`).
    pub fn jacobians(
        &self,
        s: &QuadState,
        v: &QuadInput,
    ) -> (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
        let mut A = SMatrix::<f64, NX, NX>::zeros();
        let mut B = SMatrix::<f64, NX, NU>::zeros();
        let f: f64 = (0..4).map(|i| self.thrust(v[i])).sum();
        let kv = self.thrust_gain();
        let (st, ct) = s[idx::THETA].sin_cos();
        let (sp, cp) = s[idx::PHI].sin_cos();
        let m = self.mass;
        let l = self.arm_length;
        for i in 0..6 {
            A[(i, i + 6)] = 1.0;
        }
        use idx::*;
        A[(DX, THETA)] = -f * ct / m;
        A[(DX, DX)] = -self.drag / m;
        A[(DY, THETA)] = -f * st * sp / m;
        A[(DY, PHI)] = f * ct * cp / m;
        A[(DY, DY)] = -self.drag / m;
        A[(DZ, THETA)] = -f * st * cp / m;
        A[(DZ, PHI)] = -f * ct * sp / m;
        A[(DZ, DZ)] = -self.drag / m;
        for j in 0..4 {
            B[(DX, j)] = -kv * st / m;
            B[(DY, j)] = kv * ct * sp / m;
            B[(DZ, j)] = kv * ct * cp / m;
        }
        B[(DTHETA, 1)] = kv * l / self.ixx;
        B[(DTHETA, 3)] = -kv * l / self.ixx;
        B[(DPHI, 0)] = -kv * l / self.iyy;
        B[(DPHI, 2)] = kv * l / self.iyy;
        let yaw = kv * l / self.izz;
        B[(DPSI, 0)] = -yaw;
        B[(DPSI, 1)] = yaw;
        B[(DPSI, 2)] = -yaw;
        B[(DPSI, 3)] = yaw;
        (A, B)
    }
}

/// The simulated vehicle: parameters, state and a fixed-step RK4 integrator.
#[derive(Debug, Clone)]
pub struct Quadcopter {
    /// Physical parameters.
    pub params: QuadParams,
    /// Current state.
    pub state: QuadState,
    /// RK4 sub-steps per call of [`Quadcopter::step`].
    pub substeps: usize,
}

impl Quadcopter {
    /// A vehicle at rest at `state` integrated with `substeps` RK4 steps per sample (at least 1).
    pub fn new(params: QuadParams, state: QuadState, substeps: usize) -> Self {
        Quadcopter {
            params,
            state,
            substeps: substeps.max(1),
        }
    }

    /// Advance by `dt` seconds with the voltages `v` held constant (zero-order hold), by
    /// `substeps` classical RK4 steps.
    pub fn step(&mut self, v: &QuadInput, dt: f64) {
        self.state = rk4(&self.params, &self.state, v, dt, self.substeps);
    }
}

/// `n` classical RK4 steps of length `dt / n` of the nonlinear dynamics from `s` under `v`.
pub fn rk4(p: &QuadParams, s: &QuadState, v: &QuadInput, dt: f64, n: usize) -> QuadState {
    let n = n.max(1);
    let h = dt / n as f64;
    let mut x = *s;
    for _ in 0..n {
        let k1 = p.deriv(&x, v);
        let k2 = p.deriv(&(x + k1 * (0.5 * h)), v);
        let k3 = p.deriv(&(x + k2 * (0.5 * h)), v);
        let k4 = p.deriv(&(x + k3 * h), v);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_voltage_matches_spec() {
        let p = QuadParams::default();
        assert!((p.hover_voltage() - 4.96444).abs() < 1e-5);
        assert!((p.thrust(p.hover_voltage()) - p.mass * p.gravity / 4.0).abs() < 1e-12);
    }

    #[test]
    fn thrust_clip_is_an_option() {
        let mut p = QuadParams::default();
        assert!(p.thrust(0.0) < 0.0);
        assert!(p.thrust(p.dead_band_voltage()).abs() < 1e-15);
        p.thrust_clip = true;
        assert_eq!(p.thrust(0.0), 0.0);
        assert!(p.thrust(1.0) > 0.0);
    }

    #[test]
    fn validate_rejects_bad_values() {
        let mut p = QuadParams::default();
        assert!(p.validate().is_ok());
        p.mass = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "mass");
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("vehicle.mass"));
        p.mass = f64::NAN;
        assert!(p.validate().is_err());
    }
}
