//! Node relaxations: the QP's data with the binaries' regularization, the node's bounds, and
//! the node's QP with its Lagrangian bound rounds and the interior-point fallback.

use super::ctx::Ctx;
use super::node::Root;
use super::settings::MiqpResult;
use super::{Miqp, MiqpError, MiqpSolver};
use crate::qp::{ClarabelQp, DenseQp, LdpStatus, QpSolver, QpStatus};
use nalgebra::DVector;

/// The outcome of a node's relaxation.
pub(super) enum Relaxed {
    /// Its value (the MIQP's objective, bound rounds included) and the Lagrangian bound that
    /// goes with the QP's last reduced costs; the point is in the caller's buffer.
    Solved {
        relax: f64,
        lin_bound: Option<f64>,
    },
    Infeasible,
    /// The QP's dual bound passed the pruning level.
    Cutoff,
    Unbounded,
    /// Neither QP solver could solve it.
    Failed,
    /// The time limit passed during its solve (the node stays open).
    TimedOut,
}

/// What the scaling of the binaries' regularization needs (see
/// `MiqpSolver::rescale_regularization`).
#[derive(Debug, Clone, Default)]
pub(super) struct RegScale {
    /// Binaries without quadratic cost.
    bare: Vec<usize>,
    /// The least `c`.
    floor: f64,
    /// Rescalings left in this solve.
    left: usize,
}

impl RegScale {
    /// Before a solve of `p`: up to three rescalings when `on` and some binary has no cost.
    pub(super) fn prepare(&mut self, p: &Miqp, ctx: &Ctx, on: bool) {
        self.bare.clear();
        self.bare.extend(
            ctx.bins
                .iter()
                .copied()
                .filter(|&j| p.quad.get(&(j, j)).is_none_or(|&v| v == 0.0)),
        );
        let curv = (0..p.n())
            .filter(|&j| !ctx.is_bin[j])
            .map(|j| p.quad.get(&(j, j)).copied().unwrap_or(0.0).abs())
            .fold(0.0f64, f64::max);
        self.floor = (1e-3 * curv).max(1e-9);
        self.left = if on && !self.bare.is_empty() { 3 } else { 0 };
    }
}

/// The sparse `P`, binaries and regularization behind the dense `P` last loaded into the QP:
/// a receding-horizon solve whose problem repeats them reloads only `q` and the rows (building
/// and comparing the dense `n x n` matrix cost about 0.1 ms per solve on the UAV MPC).
#[derive(Debug, Clone, Default)]
pub(super) struct LoadedP {
    /// The record describes the QP's current `H`.
    pub(super) valid: bool,
    n: usize,
    c_reg: f64,
    quad: Vec<((usize, usize), f64)>,
    bins: Vec<usize>,
    /// Per variable: `c_reg` added to its diagonal (and `-c_reg/2` to its linear cost).
    pub(super) reg: Vec<bool>,
}

impl LoadedP {
    /// The QP's `H` is that of `p` with these binaries and regularization.
    fn repeats(&self, p: &Miqp, bins: &[usize], c_reg: f64) -> bool {
        self.valid
            && self.n == p.n()
            && self.c_reg.to_bits() == c_reg.to_bits()
            && self.bins == bins
            && self.quad.len() == p.quad.len()
            && self
                .quad
                .iter()
                .zip(&p.quad)
                .all(|(a, (k, v))| a.0 == *k && a.1.to_bits() == v.to_bits())
    }

    fn record(&mut self, p: &Miqp, bins: &[usize], c_reg: f64, reg: Vec<bool>) {
        self.valid = true;
        self.n = p.n();
        self.c_reg = c_reg;
        self.quad.clear();
        self.quad.extend(p.quad.iter().map(|(k, v)| (*k, *v)));
        self.bins.clear();
        self.bins.extend_from_slice(bins);
        self.reg = reg;
    }
}

impl MiqpSolver {
    /// Load `P` (dense, with the binary regularization where a binary has no quadratic cost;
    /// on every binary when the QP still needs regularizing) and the merged rows into the QP.
    pub(super) fn load_relaxation(&mut self, p: &Miqp, ctx: &Ctx) -> Result<(), MiqpError> {
        let n = p.n();
        let bins = &ctx.bins[..];
        if self.loaded_p.repeats(p, bins, self.c_reg) {
            // the dense P (here and in the QP) is the last one: only q and the rows are new
            let f = &mut self.f;
            f.clear();
            f.extend_from_slice(&p.q);
            for (fj, &r) in f.iter_mut().zip(&self.loaded_p.reg) {
                if r {
                    *fj -= 0.5 * self.c_reg;
                }
            }
            if !self.qp.load_sparse_same_h(n, f, &ctx.rows) {
                self.loaded_p.valid = false;
                return Err(MiqpError::NotFinite {
                    context: "problem data".into(),
                });
            }
            return Ok(());
        }
        self.loaded_p.valid = false;
        let P = &mut self.h;
        P.clear();
        P.resize(n * n, 0.0);
        for (&(i, j), &v) in &p.quad {
            if i < n && j < n {
                P[j * n + i] += v;
                if i != j {
                    P[i * n + j] += v;
                }
            }
        }
        let f = &mut self.f;
        f.clear();
        f.extend_from_slice(&p.q);
        let c_reg = self.c_reg;
        let mut regularized = vec![false; n];
        for &j in bins {
            if P[j * n + j] == 0.0 && c_reg > 0.0 {
                P[j * n + j] += c_reg;
                f[j] -= 0.5 * c_reg;
                regularized[j] = true;
            }
        }
        if !self.qp.load_sparse(n, P, f, &ctx.rows) {
            return Err(MiqpError::NotFinite {
                context: "problem data".into(),
            });
        }
        if self.qp.is_regularized() && c_reg > 0.0 {
            for &j in bins {
                if !regularized[j] {
                    P[j * n + j] += c_reg;
                    f[j] -= 0.5 * c_reg;
                    regularized[j] = true;
                }
            }
            self.qp.load_sparse(n, P, f, &ctx.rows);
        }
        if self.qp.is_nonconvex() {
            return Err(MiqpError::NotConvex);
        }
        self.loaded_p.record(p, bins, c_reg, regularized);
        Ok(())
    }

    /// The scaling of the binaries' regularization at the root, from its relaxed point `x`:
    /// the `c/2 (d - d^2)` terms weaken the relaxation by `w`; when `w` exceeds
    /// `regularization_budget (1 + |value|)`, `c` shrinks in proportion (not below `1e-6` of
    /// the largest continuous curvature, where the node QPs would turn ill-conditioned) and
    /// the QP is reloaded: the root is then solved again (at most three times). A problem
    /// scaled like the condensed MPCs keeps its `c`; one whose curvatures are far below 1 (the
    /// sparse form's 0.02 to 0.4) gets a `c` that no longer costs more than its objective.
    /// True when `c` changed.
    pub(super) fn rescale_regularization(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        root: &Root,
        x: &[f64],
    ) -> bool {
        if self.reg.left == 0 || self.c_reg <= 0.0 {
            return false;
        }
        self.reg.left -= 1;
        let c = self.c_reg;
        let weakening: f64 = self
            .reg
            .bare
            .iter()
            .map(|&j| {
                let d = x[j].clamp(0.0, 1.0);
                0.5 * c * (d - d * d)
            })
            .sum();
        let value = p.objective(x);
        let allowed = self.settings.regularization_budget * (1.0 + value.abs());
        if weakening.is_nan() || weakening <= allowed {
            self.reg.left = 0;
            return false;
        }
        let c_new = (c * allowed / weakening).max(self.reg.floor);
        if c_new >= c {
            self.reg.left = 0;
            return false;
        }
        self.c_reg = c_new;
        // the root's bound rounds re-centered the costs of the old `c`
        self.qp.uncenter();
        // same data with a smaller c: cannot turn non-finite or nonconvex
        if self.load_relaxation(p, ctx).is_err() {
            self.reg.left = 0;
        }
        self.qp.clear_working_set();
        self.restrict_to_root(ctx, root);
        true
    }

    /// Set the root's bounds and leave the rows that the root's box satisfies out of the node
    /// QPs (`ActiveSetSolver::restrict_rows`): every node's box lies inside the root's. After
    /// root fixings (obstacles out of reach, in an MPC without presolve) that is most rows.
    pub(super) fn restrict_to_root(&mut self, ctx: &Ctx, root: &Root) {
        self.apply_bounds(ctx, &root.fix, &root.base_lo, &root.base_hi);
        self.qp.restrict_rows();
    }

    /// Set the QP's bounds for the binaries' fixings `fix` (free binaries and the rest at
    /// their root bounds).
    pub(super) fn apply_bounds(&mut self, ctx: &Ctx, fix: &[i8], base_lo: &[f64], base_hi: &[f64]) {
        for (k, &j) in ctx.bins.iter().enumerate() {
            if fix[k] >= 0 {
                let v = fix[k] as f64;
                self.qp.set_row_bounds(j, v, v);
            } else {
                self.qp.set_row_bounds(j, base_lo[j], base_hi[j]);
            }
        }
        // continuous bounds and rows are constant: set them once per solve (cheap to redo)
        for r in 0..base_lo.len() {
            if r >= ctx.lb.len() || ctx.bin_of_var[r] == usize::MAX {
                self.qp.set_row_bounds(r, base_lo[r], base_hi[r]);
            }
        }
    }

    /// Solve the relaxation of the node with fixings `fix` (pruning level `level`); its point
    /// goes to `x`. Counts nodes, QP solves and iterations in `res`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn relax_node(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        root: &Root,
        fix: &[i8],
        level: f64,
        res: &mut MiqpResult,
        x: &mut Vec<f64>,
    ) -> Relaxed {
        self.apply_bounds(ctx, fix, &root.base_lo, &root.base_hi);
        // re-centered costs (below) give no bound by the QP's own value: no cutoff then
        let centered = self.qp.is_centered();
        let cutoff = if level.is_finite() && !centered {
            level - p.c
        } else {
            f64::INFINITY
        };
        let mut st = self.qp.solve_rows(cutoff);
        res.nodes += 1;
        res.qp_solves += 1;
        res.qp_iterations += self.qp.iterations();
        if st == LdpStatus::IterationLimit && self.qp.past_deadline() {
            // the time limit passed inside the solve: no retry, no fallback
            res.nodes -= 1;
            return Relaxed::TimedOut;
        }
        if matches!(st, LdpStatus::IterationLimit | LdpStatus::NumericalError) {
            self.qp.clear_working_set();
            st = self.qp.solve_rows(cutoff);
            res.qp_solves += 1;
            res.qp_iterations += self.qp.iterations();
        }
        if ctx.wide_rows && st == LdpStatus::Optimal && !ctx.rows_hold(self.qp.x(), 1e-6) {
            // a point off its rows: the QP's tolerances lost a small coefficient
            st = LdpStatus::NumericalError;
        }
        match st {
            LdpStatus::Optimal => {}
            LdpStatus::Infeasible if ctx.wide_rows => {
                x.clear();
                return self.fallback_relax(p, ctx, res, x);
            }
            LdpStatus::Infeasible => return Relaxed::Infeasible,
            LdpStatus::Cutoff => return Relaxed::Cutoff,
            LdpStatus::Unbounded => return Relaxed::Unbounded,
            LdpStatus::IterationLimit | LdpStatus::NumericalError => {}
        }
        x.clear();
        if st == LdpStatus::Optimal {
            let relax = if centered {
                f64::NEG_INFINITY
            } else {
                self.qp.ldp_objective() + p.c
            };
            x.extend_from_slice(self.qp.x());
            let (relax, lin_bound) = self.bound_rounds(p, ctx, level, relax, res, x);
            Relaxed::Solved { relax, lin_bound }
        } else {
            self.fallback_relax(p, ctx, res, x)
        }
    }

    /// Raise a node's bound `relax` by the Lagrangian bound with `x^2 = x` on the binaries and,
    /// while the node is not pruned, by proximal re-centerings of the binaries' `c/2 (d^2 - d)`
    /// term at the node's point, a warm re-solve and the Lagrangian bound at its multipliers:
    /// the bound approaches the relaxation of the MIQP's own objective (on the UAV MPC one
    /// round shrinks the tree more than tenfold; measured, see docs/solvers.md). The
    /// costs stay re-centered for the next nodes, whose solves are then proximal steps from
    /// their parent's point (also before an incumbent exists: fewer QP iterations than
    /// re-centering only once there is one; measured, see docs/solvers.md).
    fn bound_rounds(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        level: f64,
        mut relax: f64,
        res: &mut MiqpResult,
        x: &mut Vec<f64>,
    ) -> (f64, Option<f64>) {
        if !self.settings.linearized_bound {
            return (relax, None);
        }
        let Some(lb) = self.qp.linearized_binary_bound(&ctx.is_bin) else {
            return (relax, None);
        };
        relax = relax.max(lb + p.c);
        let mut lin_bound = Some(lb + p.c);
        for _ in 0..self.settings.bound_rounds {
            if relax >= level {
                break;
            }
            self.qp.recenter_binaries(&ctx.is_bin);
            let st2 = self.qp.solve_rows(f64::INFINITY);
            res.qp_solves += 1;
            res.qp_iterations += self.qp.iterations();
            if st2 != LdpStatus::Optimal {
                // keep this node's bound and point; plain costs from here
                self.qp.uncenter();
                self.qp.clear_working_set();
                break;
            }
            // `lin_bound` goes with the latest reduced costs (for the fixing)
            lin_bound = self
                .qp
                .linearized_binary_bound(&ctx.is_bin)
                .map(|lb| lb + p.c);
            if let Some(v) = lin_bound {
                relax = relax.max(v);
            }
            x.clear();
            x.extend_from_slice(self.qp.x());
        }
        (relax, lin_bound)
    }

    /// The node's relaxation by the interior-point reference solver, where the active-set QP
    /// failed twice (e.g. cycling on a degenerate infeasible node) or its verdict is checked
    /// (`Ctx::wide_rows`). Fixed variables (the node's binaries) are substituted out first: a
    /// big-M column of a fixed binary would otherwise dominate its rows' scaling.
    fn fallback_relax(
        &mut self,
        p: &Miqp,
        ctx: &Ctx,
        res: &mut MiqpResult,
        x: &mut Vec<f64>,
    ) -> Relaxed {
        let n = ctx.lb.len();
        self.qp.clear_working_set();
        let (lo, hi) = (self.qp.row_lower(), self.qp.row_upper());
        let free: Vec<usize> = (0..n).filter(|&j| lo[j] != hi[j]).collect();
        let mut xfull: Vec<f64> = (0..n).map(|j| lo[j]).collect();
        let h = nalgebra::DMatrix::from_column_slice(n, n, &self.h);
        let a = ctx.dense_a();
        let nf = free.len();
        let mut f = DVector::from_fn(nf, |i, _| self.f[free[i]]);
        for (i, &j) in free.iter().enumerate() {
            for k in (0..n).filter(|&k| lo[k] == hi[k]) {
                f[i] += h[(j, k)] * xfull[k];
            }
            xfull[j] = 0.0;
        }
        let m = a.nrows();
        let fixed: Vec<usize> = (0..n).filter(|&k| lo[k] == hi[k]).collect();
        let shift: Vec<f64> = (0..m)
            .map(|r| fixed.iter().map(|&k| a[(r, k)] * xfull[k]).sum())
            .collect();
        let mut keep = Vec::with_capacity(m);
        for r in 0..m {
            let (bl, bu) = (lo[n + r] - shift[r], hi[n + r] - shift[r]);
            if free.iter().any(|&j| a[(r, j)] != 0.0) {
                keep.push(r);
            } else if bl > 1e-9 * (1.0 + bl.abs()) || bu < -1e-9 * (1.0 + bu.abs()) {
                return Relaxed::Infeasible;
            }
        }
        let node_qp = DenseQp {
            H: h.select_rows(free.iter()).select_columns(free.iter()),
            f,
            A: a.select_rows(keep.iter()).select_columns(free.iter()),
            bl: DVector::from_fn(keep.len(), |i, _| lo[n + keep[i]] - shift[keep[i]]),
            bu: DVector::from_fn(keep.len(), |i, _| hi[n + keep[i]] - shift[keep[i]]),
            lb: DVector::from_fn(nf, |i, _| lo[free[i]]),
            ub: DVector::from_fn(nf, |i, _| hi[free[i]]),
        };
        // bounds far beyond the data (a big-M's implied 1e9) can stall the interior point
        // method: first without them, kept if its point meets them
        let far = |v: f64| v.abs() >= 1e7;
        let mut near_qp = node_qp.clone();
        let open = |v: &mut DVector<f64>, inf: f64| {
            v.iter_mut().filter(|b| far(**b)).for_each(|b| *b = inf);
        };
        open(&mut near_qp.bl, f64::NEG_INFINITY);
        open(&mut near_qp.lb, f64::NEG_INFINITY);
        open(&mut near_qp.bu, f64::INFINITY);
        open(&mut near_qp.ub, f64::INFINITY);
        let mut c = ClarabelQp::new().solve(&near_qp);
        res.qp_solves += 1;
        res.fallback_solves += 1;
        let meets = |x: &DVector<f64>| {
            let ax = &node_qp.A * x;
            let ok = |v: f64, l: f64, u: f64| {
                v >= l - 1e-9 * (1.0 + l.abs()) && v <= u + 1e-9 * (1.0 + u.abs())
            };
            (0..x.len()).all(|i| ok(x[i], node_qp.lb[i], node_qp.ub[i]))
                && (0..ax.len()).all(|r| ok(ax[r], node_qp.bl[r], node_qp.bu[r]))
        };
        if c.status != QpStatus::Optimal || !meets(&c.x) {
            c = ClarabelQp::new().solve(&node_qp);
            res.qp_solves += 1;
        }
        match c.status {
            QpStatus::Optimal => {
                for (i, &j) in free.iter().enumerate() {
                    xfull[j] = c.x[i];
                }
                let hx = &h * DVector::from_column_slice(&xfull);
                let obj: f64 = (0..n).map(|j| xfull[j] * (0.5 * hx[j] + self.f[j])).sum();
                x.extend_from_slice(&xfull);
                Relaxed::Solved {
                    relax: obj + p.c,
                    lin_bound: None,
                }
            }
            QpStatus::Infeasible => Relaxed::Infeasible,
            _ => Relaxed::Failed,
        }
    }

    /// Reduced-cost fixing: a free binary whose flip alone lifts the Lagrangian bound
    /// `lin_bound` to the pruning level keeps its preferred end in this subtree. True when the
    /// point `x` no longer satisfies the fixings.
    pub(super) fn reduced_cost_fixing(
        &self,
        ctx: &Ctx,
        fix: &mut [i8],
        lin_bound: Option<f64>,
        level: f64,
        x: &[f64],
        res: &mut MiqpResult,
    ) -> bool {
        let Some(lb) = lin_bound.filter(|_| level.is_finite()) else {
            return false;
        };
        let mut moved = false;
        let cs = self.qp.linearized_costs();
        for (k, &j) in ctx.bins.iter().enumerate() {
            let c = cs[j];
            if fix[k] < 0 && c != 0.0 && lb + c.abs() >= level {
                let v: i8 = if c > 0.0 { 0 } else { 1 };
                fix[k] = v;
                res.reduced_cost_fixings += 1;
                moved |= (x[j] - f64::from(v)).abs() > self.settings.int_tol;
            }
        }
        moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::miqp::MiqpSettings;

    /// Two continuous variables with a coupled cost, three binaries (two without cost, which
    /// get the regularization), big-M rows.
    fn problem() -> Miqp {
        let mut p = Miqp::new("t");
        let x = p.add_var("x", -5.0, 5.0);
        let y = p.add_var("y", -5.0, 5.0);
        let d: Vec<usize> = (0..3).map(|k| p.add_binary(format!("d{k}"))).collect();
        p.quad.insert((x, x), 2.0);
        p.quad.insert((x, y), 0.5);
        p.quad.insert((y, y), 1.0);
        p.quad.insert((d[2], d[2]), 0.3);
        p.q[x] = -1.0;
        p.q[y] = 0.5;
        p.add_row("m0", vec![(x, 1.0), (d[0], -4.0)], f64::NEG_INFINITY, 1.0);
        p.add_row("m1", vec![(y, 1.0), (d[1], 4.0)], -1.0, f64::INFINITY);
        p.add_row("card", d.iter().map(|&j| (j, 1.0)).collect(), 1.0, 2.0);
        p
    }

    /// A problem repeating the loaded `P` takes the short load, and loads the same costs as
    /// the full one; a changed `P` does not repeat.
    #[test]
    fn repeated_p_loads_the_costs_of_a_full_load() {
        let p = problem();
        let mut s = MiqpSolver::new(MiqpSettings::default());
        let mut ctx = Ctx::default();
        ctx.build(&p);
        s.c_reg = 0.5;
        s.load_relaxation(&p, &ctx).unwrap();
        assert!(s.loaded_p.valid);
        assert_eq!(s.loaded_p.reg, vec![false, false, true, true, false]);
        let mut p2 = p.clone();
        p2.q = vec![0.3, -0.2, 0.7, -0.1, 0.4];
        p2.rows[0].hi = 2.0;
        ctx.build(&p2);
        assert!(s.loaded_p.repeats(&p2, &ctx.bins, s.c_reg));
        s.load_relaxation(&p2, &ctx).unwrap();
        let short = (
            s.f.clone(),
            s.qp.solve_rows(f64::INFINITY),
            s.qp.x().to_vec(),
        );
        s.loaded_p.valid = false;
        s.load_relaxation(&p2, &ctx).unwrap();
        assert_eq!(short.0, s.f);
        s.qp.clear_working_set();
        let full = (s.qp.solve_rows(f64::INFINITY), s.qp.x().to_vec());
        assert_eq!(short.1, full.0);
        for (a, b) in short.2.iter().zip(&full.1) {
            assert!((a - b).abs() <= 1e-9, "{a} {b}");
        }
        let mut p3 = p2.clone();
        p3.quad.insert((1, 1), 1.5);
        assert!(!s.loaded_p.repeats(&p3, &ctx.bins, s.c_reg));
        assert!(!s.loaded_p.repeats(&p2, &ctx.bins, 0.25));
    }
}
