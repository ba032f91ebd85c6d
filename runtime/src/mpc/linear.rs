//! The lower layer: a condensed linear MPC on the four motor voltages of one quadcopter.
//!
//! Prediction model: the ZOH discretization of the hover linearization with the altitude
//! integral (`plant::linearize`), `xi(k+1) = A xi(k) + B u(k) + E zd`, `u = V - V_hover`.
//! Decision variables: the `NLu` blocked input moves `dU = [du_0; ..; du_{NLu-1}]` (4 each,
//! `u(i) = u(-1) + sum_{b <= min(i, NLu-1)} du_b`) and one slack `eps >= 0`.
//!
//! Cost `J = sum_{k=1..NL} (xi(k) - r)' Q (xi(k) - r) + dU' R dU + rho2 eps^2 + rho1 eps` with
//! `Q = diag(w)^2, R = w_du^2 I` (MPC Toolbox convention, default) or `Q = diag(w), R = w_du I`.
//! Condensed: `xi = Phi xi0 + S u(-1) + W zd + G dU`, so `H = 2 (G'QG + R)` (plus `2 rho2` on the
//! slack) and `f = 2 G'Q (Phi xi0 + S u(-1) + W zd - T r)`: every matrix is built once and each
//! sample only updates `f` and the row bounds.
//!
//! Constraints: `V_min <= V(i) <= V_max`, `i = 0..NLu-1` (hard; later inputs repeat `u(NLu-1)`);
//! `|theta(k)|, |phi(k)| <= angle_max - angle_margin + eps`, `z(k) >= z_min - eps` and optionally
//! `z(k) <= z_max + eps`, `k = 1..NL` (soft, one slack): the QP is feasible for every state.
#![allow(non_snake_case)]

use crate::plant::linearize::{discretize_zoh, linearize_hover, LinearModel, NXL, ZI};
use crate::plant::quadcopter::{
    idx, QuadInput, QuadParams, QuadState, Quadcopter, VehicleError, NU,
};
use crate::qp::active_set::{ActiveSetSolver, LdpStatus};
use crate::qp::clarabel::ClarabelQp;
use crate::qp::{DenseQp, QpSolver, QpStatus};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// How the output and rate weights enter the cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WeightConvention {
    /// MPC Toolbox: a weight multiplies the error before squaring (`Q = diag(w)^2`).
    #[default]
    Toolbox,
    /// `Q = diag(w)`, `R = w_du I`.
    Diagonal,
}

/// Which QP solver runs the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LmpcSolver {
    /// Our dense active-set QP, warm-started from the previous sample.
    #[default]
    ActiveSet,
    /// Clarabel (interior point; slower, for cross-checks).
    Clarabel,
}

/// Settings of the linear MPC (the `[lower]` table of a scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LmpcSettings {
    /// Sample time Ts (s).
    pub ts: f64,
    /// RK4 sub-steps of the simulated plant per sample.
    pub substeps: usize,
    /// Prediction horizon NL.
    pub horizon: usize,
    /// Control horizon NLu (moves blocked after it).
    pub control_horizon: usize,
    /// Output weights, one per state of `[theta, phi, psi, x, y, z, theta', phi', psi', x', y',
    /// z', zI]`.
    pub output_weights: Vec<f64>,
    /// Weight on every input-rate (voltage move).
    pub input_rate_weight: f64,
    /// How the weights enter the cost.
    pub weight_convention: WeightConvention,
    /// Lowest motor voltage (V, hard).
    pub v_min: f64,
    /// Highest motor voltage (V, hard).
    pub v_max: f64,
    /// Pitch and roll limit (rad, soft).
    pub angle_max: f64,
    /// Margin subtracted from `angle_max` in the prediction (rad), to keep the nonlinear plant
    /// inside the true limit.
    pub angle_margin: f64,
    /// Lowest altitude (m, soft).
    pub z_min: f64,
    /// Highest altitude (m, soft), if any.
    pub z_max: Option<f64>,
    /// Penalty on the squared slack.
    pub slack_quadratic: f64,
    /// Penalty on the slack (linear term). An exact penalty: above the multipliers of the soft
    /// rows, the plan uses no slack whenever the limits can be met (1e3 lets a 5 m step plan
    /// 0.05 rad past the angle limit; 1e5 does not).
    pub slack_linear: f64,
    /// QP solver.
    pub solver: LmpcSolver,
}

impl Default for LmpcSettings {
    fn default() -> Self {
        LmpcSettings {
            ts: 1.0 / 14.0,
            substeps: 10,
            horizon: 20,
            control_horizon: 3,
            output_weights: vec![
                0.0, 0.0, 10.0, 10.0, 10.0, 10.0, 1.0, 1.0, 10.0, 10.0, 10.0, 10.0, 10.0,
            ],
            input_rate_weight: 0.1,
            weight_convention: WeightConvention::Toolbox,
            v_min: 0.0,
            v_max: 11.1,
            angle_max: std::f64::consts::FRAC_PI_6,
            angle_margin: 0.0,
            z_min: 0.0,
            z_max: None,
            slack_quadratic: 1e5,
            slack_linear: 1e5,
            solver: LmpcSolver::ActiveSet,
        }
    }
}

impl LmpcSettings {
    /// Check the settings against the vehicle; the message names the first bad field.
    pub fn validate(&self, vehicle: &QuadParams) -> Result<(), LmpcError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(LmpcError::NotPositive {
                    field: name.to_string(),
                    value: v,
                })
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(LmpcError::Negative {
                    field: name.to_string(),
                    value: v,
                })
            }
        };
        pos("ts", self.ts)?;
        if self.substeps == 0 || self.substeps > 10_000 {
            return Err(LmpcError::Substeps(self.substeps));
        }
        if self.horizon == 0 || self.horizon > 500 {
            return Err(LmpcError::Horizon(self.horizon));
        }
        if self.control_horizon == 0 || self.control_horizon > self.horizon {
            return Err(LmpcError::ControlHorizon {
                control_horizon: self.control_horizon,
                horizon: self.horizon,
            });
        }
        if self.output_weights.len() != NXL {
            return Err(LmpcError::OutputWeights {
                len: self.output_weights.len(),
                want: NXL,
            });
        }
        for (i, w) in self.output_weights.iter().enumerate() {
            nonneg(&format!("output_weights[{i}]"), *w)?;
        }
        pos("input_rate_weight", self.input_rate_weight)?;
        let vh = vehicle.hover_voltage();
        if !(self.v_min.is_finite() && self.v_max.is_finite() && self.v_min < vh && vh < self.v_max)
        {
            return Err(LmpcError::Voltages {
                v_min: self.v_min,
                v_max: self.v_max,
                hover: vh,
            });
        }
        pos("angle_max", self.angle_max)?;
        nonneg("angle_margin", self.angle_margin)?;
        if self.angle_margin >= self.angle_max {
            return Err(LmpcError::AngleMargin);
        }
        if !self.z_min.is_finite() {
            return Err(LmpcError::ZMin);
        }
        if let Some(zmax) = self.z_max {
            if !(zmax.is_finite() && zmax > self.z_min) {
                return Err(LmpcError::ZMax(zmax));
            }
        }
        pos("slack_quadratic", self.slack_quadratic)?;
        nonneg("slack_linear", self.slack_linear)?;
        Ok(())
    }

    /// The (output, rate) weights as they enter the cost, per the convention.
    fn cost_weights(&self) -> (Vec<f64>, f64) {
        match self.weight_convention {
            WeightConvention::Toolbox => (
                self.output_weights.iter().map(|w| w * w).collect(),
                self.input_rate_weight * self.input_rate_weight,
            ),
            WeightConvention::Diagonal => (self.output_weights.clone(), self.input_rate_weight),
        }
    }
}

/// Why the linear MPC refused its vehicle or settings; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LmpcError {
    /// The vehicle's parameters are invalid.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A setting (`ts`, `input_rate_weight`, ...) that must be finite and positive.
    #[error("lower.{field} = {value} must be finite and positive")]
    NotPositive {
        /// The field of [`LmpcSettings`].
        field: String,
        /// Its value.
        value: f64,
    },
    /// A setting (`angle_margin`, `output_weights[i]`, ...) that must be finite and >= 0.
    #[error("lower.{field} = {value} must be finite and >= 0")]
    Negative {
        /// The field of [`LmpcSettings`] (with the index for a weight).
        field: String,
        /// Its value.
        value: f64,
    },
    /// `substeps` outside 1..=10000 (the value).
    #[error("lower.substeps = {0} must be in 1..=10000")]
    Substeps(usize),
    /// `horizon` outside 1..=500 (the value).
    #[error("lower.horizon = {0} must be in 1..=500")]
    Horizon(usize),
    /// `control_horizon` outside 1..=horizon.
    #[error("lower.control_horizon = {control_horizon} must be in 1..=horizon ({horizon})")]
    ControlHorizon {
        /// The control horizon.
        control_horizon: usize,
        /// The prediction horizon.
        horizon: usize,
    },
    /// `output_weights` of the wrong length.
    #[error("lower.output_weights has {len} entries, expected {want}")]
    OutputWeights {
        /// Its length.
        len: usize,
        /// The number of predicted outputs.
        want: usize,
    },
    /// `v_min`, `v_max` not finite or not around the hover voltage.
    #[error("lower.v_min = {v_min} and lower.v_max = {v_max} must bracket the hover voltage {hover:.5} V")]
    Voltages {
        /// The lowest voltage.
        v_min: f64,
        /// The highest voltage.
        v_max: f64,
        /// The vehicle's hover voltage.
        hover: f64,
    },
    /// `angle_margin >= angle_max`.
    #[error("lower.angle_margin must be smaller than lower.angle_max")]
    AngleMargin,
    /// `z_min` is NaN or infinite.
    #[error("lower.z_min must be finite")]
    ZMin,
    /// `z_max` (the value) not finite or not above `z_min`.
    #[error("lower.z_max = {0} must be finite and above z_min")]
    ZMax(f64),
}

/// What happened at one controller sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleInfo {
    /// Status of the QP.
    pub status: QpStatus,
    /// True when the QP failed and the shifted previous plan was applied instead.
    pub fallback: bool,
    /// The slack of the soft constraints in the plan (0 when none is violated).
    pub slack: f64,
    /// QP iterations.
    pub iterations: usize,
}

/// Counters over the life of a controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LmpcStats {
    /// Samples computed.
    pub samples: usize,
    /// Samples where the QP did not end Optimal (or gave a non-finite point) and the fallback ran.
    pub fallbacks: usize,
    /// Samples whose plan used a positive slack (a soft limit predicted active).
    pub slack_active: usize,
}

/// The QP solver behind the controller.
enum Backend {
    /// Our active-set solver through its allocation-free interface, warm-started.
    ActiveSet(Box<ActiveSetSolver>),
    /// Any solver behind the trait.
    Other(Box<dyn QpSolver + Send>),
}

/// The linear MPC of one vehicle: constant condensed matrices, the QP buffer and the solver.
pub struct LinearMpc {
    settings: LmpcSettings,
    vehicle: QuadParams,
    model: LinearModel,
    nv: usize,
    /// `f(0..nv-1) = Fp p`, `p = [xi0 (13); u(-1) (4); xd, yd, zd]`.
    Fp: DMatrix<f64>,
    /// Soft rows: `A_soft z <= cb - Yp p`.
    Yp: DMatrix<f64>,
    cb: DVector<f64>,
    n_volt_rows: usize,
    qp: DenseQp,
    backend: Backend,
    xsol: Vec<f64>,
    // per-sample state
    p: DVector<f64>,
    tmp_rows: DVector<f64>,
    tmp_f: DVector<f64>,
    u_prev: QuadInput,
    plan: Vec<f64>,
    plan_age: usize,
    z_int: f64,
    last_z: Option<(f64, f64)>,
    stats: LmpcStats,
}

impl std::fmt::Debug for LinearMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinearMpc")
            .field("settings", &self.settings)
            .field("nv", &self.nv)
            .field("rows", &self.qp.A.nrows())
            .field("stats", &self.stats)
            .finish()
    }
}

/// The condensed prediction over the horizon: `xi(j) = Pp p + G dU` for `j = 1..NL` (rows
/// `(j-1)*13 .. j*13`), `p = [xi0 (13); u(-1) (4); xd, yd, zd]`.
struct Prediction {
    /// Columns `[Phi | S | R3]`, where `R3` maps `(xd, yd, zd)`: only `zd` enters, through `W`.
    Pp: DMatrix<f64>,
    /// The moves' effect.
    G: DMatrix<f64>,
    nl: usize,
    nlu: usize,
}

/// The constraint rows: the voltage rows (two-sided) then the soft rows `A_soft z <= cb - Yp p`
/// (one-sided, upper).
struct Rows {
    A: DMatrix<f64>,
    Yp: DMatrix<f64>,
    cb: DVector<f64>,
}

impl Prediction {
    fn new(model: &LinearModel, nl: usize, nlu: usize) -> Prediction {
        let nd = NU * nlu;
        let np = NXL + NU + 3;
        let ntot = nl * NXL;
        let A = DMatrix::from_column_slice(NXL, NXL, model.A.as_slice());
        let B = DMatrix::from_column_slice(NXL, NU, model.B.as_slice());
        let E = DMatrix::from_column_slice(NXL, 1, model.E.as_slice());
        let mut Pp = DMatrix::<f64>::zeros(ntot, np);
        let mut G = DMatrix::<f64>::zeros(ntot, nd);
        // running sums: Apow = A^j, SB(j) = sum_{i<j} A^{j-1-i} B, SE(j) similarly for E
        let mut Apow = DMatrix::<f64>::identity(NXL, NXL);
        // powers A^0..A^{NL-1} applied to B
        let mut AiB: Vec<DMatrix<f64>> = Vec::with_capacity(nl);
        let mut cur = B.clone();
        for _ in 0..nl {
            AiB.push(cur.clone());
            cur = &A * &cur;
        }
        let mut SE = DMatrix::<f64>::zeros(NXL, 1);
        for j in 1..=nl {
            Apow = &A * &Apow;
            SE = &A * &SE + &E;
            let r0 = (j - 1) * NXL;
            Pp.view_mut((r0, 0), (NXL, NXL)).copy_from(&Apow);
            // S(j) = sum_{i=0}^{j-1} A^{j-1-i} B
            let mut S = DMatrix::<f64>::zeros(NXL, NU);
            for i in 0..j {
                S += &AiB[j - 1 - i];
            }
            Pp.view_mut((r0, NXL), (NXL, NU)).copy_from(&S);
            Pp.view_mut((r0, NXL + NU + 2), (NXL, 1)).copy_from(&SE);
            // G(j, b) = sum_{i=b}^{j-1} A^{j-1-i} B for blocks b <= j-1 (u(i) contains du_b
            // for i >= b)
            for b in 0..nlu.min(j) {
                let mut Gb = DMatrix::<f64>::zeros(NXL, NU);
                for i in b..j {
                    Gb += &AiB[j - 1 - i];
                }
                G.view_mut((r0, b * NU), (NXL, NU)).copy_from(&Gb);
            }
        }
        Prediction { Pp, G, nl, nlu }
    }

    /// The Hessian `H` (the moves and the slack) and `Fp` with `f(0..nd) = Fp p`.
    fn cost(&self, settings: &LmpcSettings) -> (DMatrix<f64>, DMatrix<f64>) {
        let (G, nl) = (&self.G, self.nl);
        let nd = NU * self.nlu;
        let nv = nd + 1;
        let ntot = nl * NXL;
        // reference: xi_ref(j) has x, y, z = xd, yd, zd -> subtract from the x, y, z rows
        let mut Pr = self.Pp.clone();
        for j in 0..nl {
            for a in 0..3 {
                Pr[(j * NXL + idx::X + a, NXL + NU + a)] -= 1.0;
            }
        }
        let (w, wdu) = settings.cost_weights();
        let qdiag = DVector::from_fn(ntot, |r, _| w[r % NXL]);
        // G'Q
        let mut GtQ = G.transpose();
        for c in 0..ntot {
            let q = qdiag[c];
            GtQ.column_mut(c).scale_mut(q);
        }
        let mut H = DMatrix::<f64>::zeros(nv, nv);
        let Hd = (&GtQ * G) * 2.0 + DMatrix::<f64>::identity(nd, nd) * (2.0 * wdu);
        H.view_mut((0, 0), (nd, nd)).copy_from(&Hd);
        H[(nd, nd)] = 2.0 * settings.slack_quadratic;
        // symmetrize exactly
        let Ht = H.transpose();
        let H = (H + Ht) * 0.5;
        let Fp = (&GtQ * &Pr) * 2.0;
        (H, Fp)
    }

    /// The voltage rows on the blocked inputs, then one soft row per limit and step.
    fn rows(&self, settings: &LmpcSettings) -> Rows {
        let (Pp, G, nl, nlu) = (&self.Pp, &self.G, self.nl, self.nlu);
        let nd = NU * nlu;
        let nv = nd + 1;
        let np = NXL + NU + 3;
        let n_volt_rows = nd;
        let amax = settings.angle_max - settings.angle_margin;
        // soft row list: (state index, sign, bound) with sign*xi(j)[index] - eps <= bound
        let mut soft: Vec<(usize, f64, f64)> = vec![
            (idx::THETA, 1.0, amax),
            (idx::THETA, -1.0, amax),
            (idx::PHI, 1.0, amax),
            (idx::PHI, -1.0, amax),
            (idx::Z, -1.0, -settings.z_min),
        ];
        if let Some(zmax) = settings.z_max {
            soft.push((idx::Z, 1.0, zmax));
        }
        let ns = soft.len() * nl;
        let m = n_volt_rows + ns;
        let mut Aq = DMatrix::<f64>::zeros(m, nv);
        for i in 0..nlu {
            for b in 0..=i {
                for k in 0..NU {
                    Aq[(i * NU + k, b * NU + k)] = 1.0;
                }
            }
        }
        let mut Yp = DMatrix::<f64>::zeros(ns, np);
        let mut cb = DVector::<f64>::zeros(ns);
        for (c, &(si, sign, bound)) in soft.iter().enumerate() {
            for j in 0..nl {
                let r = c * nl + j;
                let src = j * NXL + si;
                for v in 0..nd {
                    Aq[(n_volt_rows + r, v)] = sign * G[(src, v)];
                }
                Aq[(n_volt_rows + r, nd)] = -1.0;
                for v in 0..np {
                    Yp[(r, v)] = sign * Pp[(src, v)];
                }
                cb[r] = bound;
            }
        }
        Rows { A: Aq, Yp, cb }
    }
}

impl LinearMpc {
    /// Build the controller with the solver chosen in the settings. Fails on invalid settings.
    pub fn new(vehicle: &QuadParams, settings: &LmpcSettings) -> Result<Self, LmpcError> {
        let backend = match settings.solver {
            LmpcSolver::ActiveSet => Backend::ActiveSet(Box::default()),
            LmpcSolver::Clarabel => Backend::Other(Box::new(ClarabelQp::new())),
        };
        Self::build(vehicle, settings, backend)
    }

    /// Build the controller around any QP solver behind the trait (allocates per solve; the
    /// settings' `solver` field is ignored).
    pub fn with_solver(
        vehicle: &QuadParams,
        settings: &LmpcSettings,
        solver: Box<dyn QpSolver + Send>,
    ) -> Result<Self, LmpcError> {
        Self::build(vehicle, settings, Backend::Other(solver))
    }

    fn build(
        vehicle: &QuadParams,
        settings: &LmpcSettings,
        backend: Backend,
    ) -> Result<Self, LmpcError> {
        vehicle.validate()?;
        settings.validate(vehicle)?;
        let model = discretize_zoh(&linearize_hover(vehicle), settings.ts);
        let (nl, nlu) = (settings.horizon, settings.control_horizon);
        let nd = NU * nlu; // moves
        let nv = nd + 1; // + slack
        let np = NXL + NU + 3;
        let pred = Prediction::new(&model, nl, nlu);
        let (H, Fp) = pred.cost(settings);
        let rows = pred.rows(settings);
        let ns = rows.Yp.nrows();
        let m = rows.A.nrows();
        let mut lb = DVector::from_element(nv, f64::NEG_INFINITY);
        lb[nd] = 0.0;
        let mut qp = DenseQp {
            H,
            f: DVector::zeros(nv),
            A: rows.A,
            bl: DVector::from_element(m, f64::NEG_INFINITY),
            bu: DVector::from_element(m, f64::INFINITY),
            lb,
            ub: DVector::from_element(nv, f64::INFINITY),
        };
        qp.f[nd] = settings.slack_linear;
        Ok(LinearMpc {
            settings: settings.clone(),
            vehicle: *vehicle,
            model,
            nv,
            Fp,
            Yp: rows.Yp,
            cb: rows.cb,
            n_volt_rows: nd,
            qp,
            backend,
            xsol: vec![0.0; nv],
            p: DVector::zeros(np),
            tmp_rows: DVector::zeros(ns),
            tmp_f: DVector::zeros(nd),
            u_prev: QuadInput::zeros(),
            plan: vec![0.0; nd],
            plan_age: usize::MAX,
            z_int: 0.0,
            last_z: None,
            stats: LmpcStats::default(),
        })
    }

    /// The unconstrained control law's first move `du_0 = K p` (4 x 20), with
    /// `p = [xi0 (13); u(-1) (4); xd, yd, zd]`: what the controller does while no limit is active
    /// (for stability analysis). `None` if the Hessian is singular.
    pub fn unconstrained_gain(&self) -> Option<DMatrix<f64>> {
        let nd = self.nv - 1;
        let h = self.qp.H.view((0, 0), (nd, nd)).into_owned();
        let chol = h.cholesky()?;
        let sol = chol.solve(&self.Fp);
        Some(-sol.rows(0, NU).into_owned())
    }

    /// The solution `[dU; eps]` of the last successful QP.
    pub fn last_solution(&self) -> &[f64] {
        &self.xsol
    }

    /// The settings the controller was built with.
    pub fn settings(&self) -> &LmpcSettings {
        &self.settings
    }

    /// The discrete prediction model.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The QP as posed at the last sample (constant H and A; f and bounds of that sample).
    pub fn qp(&self) -> &DenseQp {
        &self.qp
    }

    /// Counters since construction or the last [`LinearMpc::reset`].
    pub fn stats(&self) -> LmpcStats {
        self.stats
    }

    /// The altitude integral `zI` the controller holds.
    pub fn z_integral(&self) -> f64 {
        self.z_int
    }

    /// Forget the past: previous voltages `v_prev`, integral zero, counters zero.
    pub fn reset(&mut self, v_prev: &QuadInput) {
        self.u_prev = v_prev - QuadInput::repeat(self.model.v_hover);
        self.plan.iter_mut().for_each(|v| *v = 0.0);
        self.plan_age = usize::MAX;
        self.z_int = 0.0;
        self.last_z = None;
        self.stats = LmpcStats::default();
    }

    /// Pose the QP of the current sample for the measured plant state `s`, the controller's
    /// altitude integral and the reference `(xd, yd, zd)`: only `f` and the row bounds change.
    fn update_qp(&mut self, s: &QuadState, reference: &[f64; 3]) {
        for i in 0..12 {
            self.p[i] = s[i];
        }
        self.p[ZI] = self.z_int;
        for k in 0..NU {
            self.p[NXL + k] = self.u_prev[k];
        }
        for (a, r) in reference.iter().enumerate() {
            self.p[NXL + NU + a] = *r;
        }
        let nd = self.nv - 1;
        self.tmp_f.gemv(1.0, &self.Fp, &self.p, 0.0);
        self.qp.f.rows_mut(0, nd).copy_from(&self.tmp_f);
        let vh = self.model.v_hover;
        for r in 0..self.n_volt_rows {
            let k = r % NU;
            self.qp.bl[r] = self.settings.v_min - vh - self.u_prev[k];
            self.qp.bu[r] = self.settings.v_max - vh - self.u_prev[k];
        }
        self.tmp_rows.copy_from(&self.cb);
        self.tmp_rows.gemv(-1.0, &self.Yp, &self.p, 1.0);
        let n = self.tmp_rows.len();
        self.qp
            .bu
            .rows_mut(self.n_volt_rows, n)
            .copy_from(&self.tmp_rows);
    }

    /// One controller sample: update the altitude integral from the measured `s`, solve the QP
    /// for the reference `(xd, yd, zd)`, return the motor voltages to hold until the next sample.
    /// A failed QP applies the previous plan shifted by one move (counted in the stats); so does
    /// a non-finite state or reference, which never reaches the QP (nor the altitude integral).
    pub fn step(&mut self, s: &QuadState, reference: [f64; 3]) -> (QuadInput, SampleInfo) {
        let finite = s.iter().all(|v| v.is_finite()) && reference.iter().all(|v| v.is_finite());
        let (status, iterations) = if finite {
            let z = s[idx::Z];
            if let Some((z_prev, zd_prev)) = self.last_z {
                // trapezoidal integral of z - zd over the last sample
                self.z_int += self.settings.ts * (0.5 * (z_prev + z) - zd_prev);
            }
            self.last_z = Some((z, reference[2]));
            self.update_qp(s, &reference);
            self.solve_qp()
        } else {
            (QpStatus::NumericalError, 0)
        };
        let nd = self.nv - 1;
        let ok = status == QpStatus::Optimal && self.xsol.iter().all(|v| v.is_finite());
        self.stats.samples += 1;
        let mut du = QuadInput::zeros();
        let mut slack = 0.0;
        if ok {
            self.plan.copy_from_slice(&self.xsol[..nd]);
            self.plan_age = 0;
            for k in 0..NU {
                du[k] = self.plan[k];
            }
            slack = self.xsol[nd].max(0.0);
            if slack > 1e-9 {
                self.stats.slack_active += 1;
            }
        } else {
            self.stats.fallbacks += 1;
            self.plan_age = self.plan_age.saturating_add(1);
            let b = self.plan_age;
            if b < self.settings.control_horizon {
                for k in 0..NU {
                    du[k] = self.plan[b * NU + k];
                }
            }
        }
        let vh = self.model.v_hover;
        let mut v = QuadInput::zeros();
        for k in 0..NU {
            let vk = (vh + self.u_prev[k] + du[k]).clamp(self.settings.v_min, self.settings.v_max);
            v[k] = vk;
            self.u_prev[k] = vk - vh;
        }
        (
            v,
            SampleInfo {
                status,
                fallback: !ok,
                slack,
                iterations,
            },
        )
    }

    /// Solve the posed QP into `xsol`; no allocation on the active-set path.
    fn solve_qp(&mut self) -> (QpStatus, usize) {
        match &mut self.backend {
            Backend::ActiveSet(s) => {
                let q = &self.qp;
                let (n, m) = (q.f.len(), q.A.nrows());
                if !s.load(n, m, q.H.as_slice(), q.f.as_slice(), q.A.as_slice()) {
                    return (QpStatus::NumericalError, 0);
                }
                s.load_bounds(
                    q.lb.as_slice(),
                    q.ub.as_slice(),
                    q.bl.as_slice(),
                    q.bu.as_slice(),
                );
                let st = s.solve_rows(f64::INFINITY);
                if st != LdpStatus::Optimal {
                    s.clear_working_set();
                } else {
                    self.xsol.copy_from_slice(s.x());
                }
                (st.to_qp(), s.iterations())
            }
            Backend::Other(s) => {
                let sol = s.solve(&self.qp);
                if sol.status == QpStatus::Optimal && sol.x.len() == self.xsol.len() {
                    self.xsol.copy_from_slice(sol.x.as_slice());
                    (sol.status, sol.iterations)
                } else if sol.status == QpStatus::Optimal {
                    (QpStatus::NumericalError, sol.iterations)
                } else {
                    (sol.status, sol.iterations)
                }
            }
        }
    }

    /// The vehicle parameters the controller was built for.
    pub fn vehicle(&self) -> &QuadParams {
        &self.vehicle
    }
}

/// One vehicle in closed loop: the nonlinear plant driven by its linear MPC.
#[derive(Debug)]
pub struct ClosedLoop {
    /// The simulated plant.
    pub plant: Quadcopter,
    /// Its controller.
    pub mpc: LinearMpc,
    /// The voltages applied over the last sample.
    pub voltages: QuadInput,
}

impl ClosedLoop {
    /// A vehicle hovering at `start` (previous voltages = hover voltage), with its controller.
    pub fn new(
        vehicle: &QuadParams,
        settings: &LmpcSettings,
        start: [f64; 3],
    ) -> Result<Self, LmpcError> {
        let mpc = LinearMpc::new(vehicle, settings)?;
        Ok(Self::with_mpc(mpc, start))
    }

    /// A vehicle hovering at `start` around a given controller (which is reset).
    pub fn with_mpc(mut mpc: LinearMpc, start: [f64; 3]) -> Self {
        let vh = QuadInput::repeat(mpc.model().v_hover);
        mpc.reset(&vh);
        let mut s = QuadState::zeros();
        s[idx::X] = start[0];
        s[idx::Y] = start[1];
        s[idx::Z] = start[2];
        let plant = Quadcopter::new(*mpc.vehicle(), s, mpc.settings().substeps);
        ClosedLoop {
            plant,
            mpc,
            voltages: vh,
        }
    }

    /// One sample: the controller measures the state, the plant flies `Ts` under its voltages.
    pub fn step(&mut self, reference: [f64; 3]) -> SampleInfo {
        let (v, info) = self.mpc.step(&self.plant.state, reference);
        self.voltages = v;
        let ts = self.mpc.settings().ts;
        self.plant.step(&v, ts);
        info
    }

    /// Position `(x, y, z)` now.
    pub fn position(&self) -> [f64; 3] {
        let s = &self.plant.state;
        [s[idx::X], s[idx::Y], s[idx::Z]]
    }
}

/// A recorded closed-loop run: sample `k` holds the state at `k Ts` and the voltages and
/// reference applied over `[k Ts, (k+1) Ts)`; `states` has one more entry than the others.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Sample time (s).
    pub ts: f64,
    /// Plant states at `0, Ts, .., n Ts`.
    pub states: Vec<QuadState>,
    /// Voltages over each sample.
    pub voltages: Vec<QuadInput>,
    /// References `(xd, yd, zd)` over each sample.
    pub references: Vec<[f64; 3]>,
    /// Per-sample controller outcomes.
    pub info: Vec<SampleInfo>,
}

impl Trace {
    /// Number of samples run.
    pub fn len(&self) -> usize {
        self.voltages.len()
    }

    /// True when nothing was run.
    pub fn is_empty(&self) -> bool {
        self.voltages.is_empty()
    }

    /// Samples where the QP failed and the fallback plan ran.
    pub fn fallbacks(&self) -> usize {
        self.info.iter().filter(|i| i.fallback).count()
    }
}

/// Run `n` samples of `cl` with the reference `reference(k)` at sample `k`, recording a trace.
pub fn run_closed_loop(
    cl: &mut ClosedLoop,
    n: usize,
    mut reference: impl FnMut(usize) -> [f64; 3],
) -> Trace {
    let mut tr = Trace {
        ts: cl.mpc.settings().ts,
        states: Vec::with_capacity(n + 1),
        voltages: Vec::with_capacity(n),
        references: Vec::with_capacity(n),
        info: Vec::with_capacity(n),
    };
    tr.states.push(cl.plant.state);
    for k in 0..n {
        let r = reference(k);
        let info = cl.step(r);
        tr.states.push(cl.plant.state);
        tr.voltages.push(cl.voltages);
        tr.references.push(r);
        tr.info.push(info);
    }
    tr
}
