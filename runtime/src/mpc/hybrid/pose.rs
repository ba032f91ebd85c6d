//! Per step: the row bounds, linear cost and constant of the posed MIQP from `x(0)`, `u(-1)` and
//! the references, and the warm-start hint; the cost terms and the binaries' regularization.

use super::*;

/// Which reference a cost term tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RefOf {
    Y(usize),
    X(usize),
    U(usize),
    Z(usize),
    D(usize),
    Zero,
}

/// A cost term `e' Q e` with `e = exprs - ref`.
#[derive(Debug, Clone)]
pub(super) struct CostTerm {
    pub(super) exprs: Vec<Aff>,
    pub(super) Q: DMatrix<f64>,
    pub(super) of: RefOf,
}

impl HybridMpc {
    /// Validate the per-step inputs and write them into the MIQP (row bounds, linear cost,
    /// constant). Returns the first violated row on `x(0)` alone, if any.
    pub fn pose(
        &mut self,
        x0: &[f64],
        u_prev: &[f64],
        refs: &References,
    ) -> Result<Option<String>, HybridError> {
        let (nx, nu) = (self.mld.nx, self.mld.nu);
        if x0.len() != nx {
            return Err(InputError::StateLength { len: x0.len(), nx }.into());
        }
        if u_prev.len() != nu {
            return Err(InputError::InputLength {
                len: u_prev.len(),
                nu,
            }
            .into());
        }
        if let Some(v) = x0.iter().find(|v| !v.is_finite()) {
            return Err(InputError::StateEntry(*v).into());
        }
        if let Some(v) = u_prev.iter().find(|v| !v.is_finite()) {
            return Err(InputError::InputEntry(*v).into());
        }
        let N = self.n;
        let m = &self.mld;
        for (r, dim, what) in [
            (&refs.y, m.ny, "y"),
            (&refs.x, m.nx, "x"),
            (&refs.u, m.nu, "u"),
            (&refs.z, m.nz, "z"),
            (&refs.d, m.nd, "d"),
        ] {
            if let Some(r) = r {
                r.check(dim, N, what)?;
            }
        }
        self.theta[..nx].copy_from_slice(x0);
        self.theta[nx..].copy_from_slice(u_prev);
        let th = &self.theta;
        let dot = |v: &[(usize, f64)]| v.iter().map(|&(i, a)| a * th[i]).sum::<f64>();
        for pr in &self.param_rows {
            let s = dot(&pr.th);
            let row = &mut self.miqp.rows[pr.row];
            row.lo = pr.lo0 - s;
            row.hi = pr.hi0 - s;
        }
        let mut failed = None;
        for cr in &self.check_rows {
            let s = dot(&cr.th);
            let tol = 1e-9 * (1.0 + s.abs());
            if s < cr.lo0 - tol || s > cr.hi0 + tol {
                failed = Some(cr.what.clone());
                break;
            }
        }
        // linear cost and constant
        self.miqp.q.copy_from_slice(&self.q_const);
        let mut c = 0.0;
        let mut s = Vec::new();
        let mut qs = Vec::new();
        for t in &self.costs {
            let r: Option<&[f64]> = match t.of {
                RefOf::Y(k) => refs.y.as_ref().map(|r| r.at(k)),
                RefOf::X(k) => refs.x.as_ref().map(|r| r.at(k)),
                RefOf::U(k) => refs.u.as_ref().map(|r| r.at(k)),
                RefOf::Z(k) => refs.z.as_ref().map(|r| r.at(k)),
                RefOf::D(k) => refs.d.as_ref().map(|r| r.at(k)),
                RefOf::Zero => None,
            };
            s.clear();
            for (a, e) in t.exprs.iter().enumerate() {
                s.push(e.c + dot(&e.th) - r.map_or(0.0, |r| r[a]));
            }
            qs.clear();
            for a in 0..s.len() {
                qs.push((0..s.len()).map(|bb| t.Q[(a, bb)] * s[bb]).sum::<f64>());
            }
            for (a, e) in t.exprs.iter().enumerate() {
                c += s[a] * qs[a];
                for &(j, v) in &e.w {
                    self.miqp.q[j] += 2.0 * qs[a] * v;
                }
            }
        }
        self.miqp.c = c;
        Ok(failed)
    }

    /// The previous solution's binaries shifted one step; the last step's (and any binary
    /// without a counterpart) are left free (NaN), so the branch-and-bound completes the
    /// shifted plan by a small search instead of guessing them.
    pub(super) fn shifted_hint(&self) -> Option<Vec<f64>> {
        let prev = self.last_hint.as_ref()?;
        let mut out = Vec::with_capacity(self.bin_keys.len());
        for &(j, key) in &self.bin_keys {
            let from = (j + 1 < self.n)
                .then(|| self.bin_table[j + 1][key])
                .flatten();
            let v = from
                .and_then(|v| self.bin_index(v))
                .map_or(f64::NAN, |k| prev[k]);
            out.push(v);
        }
        Some(out)
    }

    pub(super) fn bin_index(&self, var: usize) -> Option<usize> {
        // binaries are numbered in variable order
        self.bins.binary_search(&var).ok()
    }
}

/// Whether the dense `P` is clearly positive definite (Cholesky pivots above 1e-10 of the
/// largest diagonal entry).
pub(super) fn definite(p: &Miqp) -> bool {
    let P = p.dense_P();
    let n = P.nrows();
    let maxd = (0..n).map(|i| P[(i, i)]).fold(0.0f64, f64::max);
    match P.cholesky() {
        Some(ch) => {
            let l = ch.l_dirty();
            (0..n).all(|i| l[(i, i)] * l[(i, i)] > 1e-10 * maxd.max(1e-300))
        }
        None => false,
    }
}

/// The cost terms of eq. (13) on the condensed expressions: outputs, states (`Qx_N` at
/// `x(N)`), inputs, increments, real auxiliaries and binaries. `Q` in the order Qy, Qx,
/// Qx_N, Qu, Qdu, Qz, Qd.
pub(super) fn cost_terms(
    Q: &[Option<DMatrix<f64>>; 7],
    ys: &[Vec<Aff>],
    xs: &[Vec<Aff>],
    steps: &[StepVars],
    mld: &Mld,
) -> Vec<CostTerm> {
    let [Qy, Qx, QxN, Qu, Qdu, Qz, Qd] = Q;
    let (N, nx, nu, nd, nz) = (steps.len(), mld.nx, mld.nu, mld.nd, mld.nz);
    let var_aff = |j: usize| Aff {
        c: 0.0,
        w: vec![(j, 1.0)],
        th: vec![],
    };
    let mut costs = Vec::new();
    if let Some(Q) = Qy {
        for (t, yt) in ys.iter().enumerate() {
            costs.push(CostTerm {
                exprs: yt.clone(),
                Q: Q.clone(),
                of: RefOf::Y(t),
            });
        }
    }
    for j in 1..=N {
        let Q = if j == N {
            QxN.as_ref().or(Qx.as_ref())
        } else {
            Qx.as_ref()
        };
        if let Some(Q) = Q {
            costs.push(CostTerm {
                exprs: xs[j].clone(),
                Q: Q.clone(),
                of: RefOf::X(j - 1),
            });
        }
    }
    for (j, s) in steps.iter().enumerate() {
        if let Some(Q) = Qu {
            costs.push(CostTerm {
                exprs: (0..nu).map(|i| var_aff(s.u + i)).collect(),
                Q: Q.clone(),
                of: RefOf::U(j),
            });
        }
        if let Some(Q) = Qdu {
            costs.push(CostTerm {
                exprs: (0..nu).map(|i| du_aff(steps, j, i, nx)).collect(),
                Q: Q.clone(),
                of: RefOf::Zero,
            });
        }
        if let Some(Q) = Qz {
            costs.push(CostTerm {
                exprs: (0..nz).map(|i| var_aff(s.z + i)).collect(),
                Q: Q.clone(),
                of: RefOf::Z(j),
            });
        }
        if let Some(Q) = Qd {
            costs.push(CostTerm {
                exprs: (0..nd).map(|i| var_aff(s.d + i)).collect(),
                Q: Q.clone(),
                of: RefOf::D(j),
            });
        }
    }
    costs
}

/// The quadratic part of the costs into the MIQP: `P += 2 L'QL`.
pub(super) fn add_quadratic_costs(miqp: &mut Miqp, costs: &[CostTerm]) {
    for t in costs {
        let m = t.exprs.len();
        for a in 0..m {
            for bb in 0..m {
                let q = t.Q[(a, bb)];
                if q == 0.0 {
                    continue;
                }
                for &(i, vi) in &t.exprs[a].w {
                    for &(k, vk) in &t.exprs[bb].w {
                        // P_ik gains 2 q vi vk; the key (min, max) collects P_ik and
                        // P_ki, so off-diagonal contributions count half
                        let v = 2.0 * q * vi * vk;
                        miqp.add_quadratic(i, k, if i == k { v } else { 0.5 * v });
                    }
                }
            }
        }
    }
    miqp.quad.retain(|_, v| *v != 0.0);
}

/// The regularization of the binaries without cost (`c/2 d^2 - c/2 d`) and, where the
/// Hessian is still singular, of the real auxiliaries (`eps z^2`); see the module docs.
/// Returns `c`, `eps` and the linear cost of the binaries' terms.
pub(super) fn regularize(
    miqp: &mut Miqp,
    cfg: &HybridConfig,
    steps: &[StepVars],
    nz: usize,
) -> (f64, f64, Vec<f64>) {
    let nvar = miqp.n();
    let max_diag = (0..nvar)
        .filter(|&j| !miqp.vars[j].binary)
        .map(|j| miqp.quad.get(&(j, j)).copied().unwrap_or(0.0))
        .fold(0.0f64, f64::max);
    let binary_reg = cfg
        .binary_regularization
        .unwrap_or((1e-4 * max_diag).max(1e-8));
    let mut q_const = vec![0.0; nvar];
    if binary_reg > 0.0 {
        for j in 0..nvar {
            if miqp.vars[j].binary && miqp.quad.get(&(j, j)).copied().unwrap_or(0.0) == 0.0 {
                miqp.add_quadratic(j, j, binary_reg);
                q_const[j] = -0.5 * binary_reg;
            }
        }
    }
    let aux_reg = match cfg.aux_regularization {
        Some(v) => v,
        None if nz > 0 && !definite(miqp) => 1e-5 * max_diag.max(1e-6),
        None => 0.0,
    };
    if aux_reg > 0.0 {
        for s in steps {
            for i in 0..nz {
                miqp.add_quadratic(s.z + i, s.z + i, 2.0 * aux_reg);
            }
        }
    }
    (binary_reg, aux_reg, q_const)
}
