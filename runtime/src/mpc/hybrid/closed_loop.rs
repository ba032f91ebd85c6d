//! The receding-horizon loop with the MLD itself as the plant.
//!
//! At every step `k` the hybrid MPC is solved from the plant state; the first planned input is
//! applied together with the planned `d(0), z(0)` (they satisfy the MLD rows at `x(k), u(k)`).
//! When a solve gives no plan (infeasible, limit without incumbent, numerical failure) the loop
//! falls back: the previous plan shifted one step more while it lasts, else the hold input (a
//! given vector, or the previous input). The plant then needs `d, z` consistent with the MLD
//! rows for the applied input: a one-step feasibility MIQP finds them; if there is none the
//! input is not admissible for the model and the loop stops with an error.
#![allow(clippy::type_complexity)]

use super::{HybridError, HybridMpc, InputError, PlantError, References};
use crate::miqp::{Miqp, MiqpSettings, MiqpStatus};
use compiler::mld::Mld;

/// Which input was applied at a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// The first input of this step's plan.
    Plan,
    /// The previous plan shifted (fallback).
    Shifted,
    /// The hold input (fallback).
    Hold,
}

impl Applied {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Applied::Plan => "plan",
            Applied::Shifted => "shifted",
            Applied::Hold => "hold",
        }
    }
}

/// One step of the closed loop.
#[derive(Debug, Clone)]
pub struct StepRecord {
    /// Step index.
    pub k: usize,
    /// Plant state at the step.
    pub x: Vec<f64>,
    /// Applied input.
    pub u: Vec<f64>,
    /// Output `y(k)` with the applied input.
    pub y: Vec<f64>,
    /// Status of this step's solve.
    pub status: MiqpStatus,
    /// Which input was applied.
    pub applied: Applied,
    /// Objective of the solve (`NaN` without plan).
    pub objective: f64,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// QP iterations.
    pub qp_iterations: usize,
    /// Time of posing and solving, seconds.
    pub solve_time_s: f64,
}

/// The outcome of a closed-loop run.
#[derive(Debug, Clone)]
pub struct ClosedLoopResult {
    /// One record per step.
    pub records: Vec<StepRecord>,
    /// The state after the last step.
    pub final_x: Vec<f64>,
    /// Steps that fell back (no plan).
    pub fallbacks: usize,
    /// Steps whose solve was infeasible.
    pub infeasible: usize,
    /// Steps that hit a limit (time or nodes), with or without incumbent.
    pub limited: usize,
}

/// Find `d, z` with `E2 d + E3 z <= E1 u + E4 x + E5` (and the MLD bounds of `z`).
pub fn consistent_aux(
    mld: &Mld,
    x: &[f64],
    u: &[f64],
    settings: &MiqpSettings,
) -> Result<Option<(Vec<f64>, Vec<f64>)>, HybridError> {
    let mut p = Miqp::new("plant_step");
    for i in 0..mld.nd {
        p.add_binary(format!("d{i}"));
    }
    for i in 0..mld.nz {
        p.add_var(format!("z{i}"), mld.zl[i], mld.zu[i]);
    }
    let mut rhs = mld.E5.clone();
    mld.E1.mul_add(u, &mut rhs);
    mld.E4.mul_add(x, &mut rhs);
    for (r, &h) in rhs.iter().enumerate() {
        let mut c: Vec<(usize, f64)> = Vec::new();
        for i in 0..mld.nd {
            let v = mld.E2.get(r, i);
            if v != 0.0 {
                c.push((i, v));
            }
        }
        for i in 0..mld.nz {
            let v = mld.E3.get(r, i);
            if v != 0.0 {
                c.push((mld.nd + i, v));
            }
        }
        if c.is_empty() {
            if h < -1e-9 * (1.0 + h.abs()) {
                return Ok(None);
            }
            continue;
        }
        p.add_row(format!("E{r}"), c, f64::NEG_INFINITY, h);
    }
    // a tiny cost on z keeps the QP definite; any feasible point will do
    for i in 0..mld.nz {
        p.add_quadratic(mld.nd + i, mld.nd + i, 1e-6);
    }
    let res = crate::miqp::solve(&p, settings).map_err(HybridError::Solver)?;
    Ok(res.x.map(|v| (v[..mld.nd].to_vec(), v[mld.nd..].to_vec())))
}

/// Run `steps` steps of the receding-horizon loop from `x0` with previous input `u_prev`.
/// `refs(k)` gives the references of step `k`; `hold` is the fallback input (default: the
/// previous input).
pub fn run_closed_loop(
    mpc: &mut HybridMpc,
    x0: &[f64],
    u_prev: &[f64],
    steps: usize,
    refs: &dyn Fn(usize) -> References,
    hold: Option<&[f64]>,
) -> Result<ClosedLoopResult, HybridError> {
    let mld = mpc.mld().clone();
    if let Some(h) = hold {
        if h.len() != mld.nu || h.iter().any(|v| !v.is_finite()) {
            return Err(InputError::Hold { nu: mld.nu }.into());
        }
    }
    let settings = mpc.solver.settings().clone();
    let mut x = x0.to_vec();
    let mut up = u_prev.to_vec();
    let mut plan: Option<(Vec<Vec<f64>>, usize)> = None;
    let mut out = ClosedLoopResult {
        records: Vec::with_capacity(steps),
        final_x: vec![],
        fallbacks: 0,
        infeasible: 0,
        limited: 0,
    };
    for k in 0..steps {
        let r = refs(k);
        let sol = mpc.solve(&x, &up, &r)?;
        match sol.status {
            MiqpStatus::Infeasible => out.infeasible += 1,
            MiqpStatus::TimeLimit | MiqpStatus::NodeLimit => out.limited += 1,
            _ => {}
        }
        let mut aux: Option<(Vec<f64>, Vec<f64>)> = None;
        let (u, applied) = if sol.has_plan() {
            plan = Some((sol.u.clone(), 0));
            let (d, z) = (sol.d[0].clone(), sol.z[0].clone());
            if mld.first_violated(&x, &sol.u[0], &d, &z, 1e-6).is_none() {
                aux = Some((d, z));
            }
            (sol.u[0].clone(), Applied::Plan)
        } else {
            out.fallbacks += 1;
            match plan.as_mut() {
                Some((p, off)) if *off + 1 < p.len() => {
                    *off += 1;
                    (p[*off].clone(), Applied::Shifted)
                }
                _ => {
                    plan = None;
                    (hold.map_or(up.clone(), |h| h.to_vec()), Applied::Hold)
                }
            }
        };
        let (u, applied, (d, z)) = match aux {
            Some(a) => (u, applied, a),
            None => match consistent_aux(&mld, &x, &u, &settings)? {
                Some(a) => (u, applied, a),
                None => {
                    // the fallback input is not admissible: try the hold input
                    let h = hold.map_or(up.clone(), |h| h.to_vec());
                    match consistent_aux(&mld, &x, &h, &settings)? {
                        Some(a) if applied != Applied::Hold => (h, Applied::Hold, a),
                        _ => {
                            return Err(PlantError::NoAuxiliary {
                                step: k,
                                input: u,
                                state: x,
                            }
                            .into())
                        }
                    }
                }
            },
        };
        let y = mld.output(&x, &u, &d, &z);
        out.records.push(StepRecord {
            k,
            x: x.clone(),
            u: u.clone(),
            y,
            status: sol.status,
            applied,
            objective: sol.objective,
            nodes: sol.nodes(),
            qp_iterations: sol.qp_iterations(),
            solve_time_s: sol.solve_time_s,
        });
        x = mld.next_state(&x, &u, &d, &z);
        up = u;
    }
    out.final_x = x;
    Ok(out)
}
