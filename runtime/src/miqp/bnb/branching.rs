//! Branching: the choice of the binary to branch on (`Branching`) and the pseudocosts that
//! the `Pseudocost` rule scores with.

use super::ctx::Ctx;
use super::settings::Branching;
use super::MiqpSolver;
use crate::qp::ActiveConstraint;

/// Observed bound gains per unit of distance moved, per binary and direction, with the
/// averages over all binaries standing in for a binary not yet branched on.
#[derive(Debug, Clone)]
pub(super) struct Pseudocosts {
    /// Per binary: (down sum, down count, up sum, up count).
    per: Vec<(f64, u32, f64, u32)>,
    /// Over all binaries: (sum, count) down and up.
    tot: [(f64, u32); 2],
    /// Average gain down and up (1 before any observation).
    avg: (f64, f64),
}

impl Pseudocosts {
    pub(super) fn new(binaries: usize) -> Self {
        Pseudocosts {
            per: vec![(0.0, 0, 0.0, 0); binaries],
            tot: [(0.0, 0); 2],
            avg: (1.0, 1.0),
        }
    }

    /// Record the gain of a child made by moving binary `k` up (or down).
    pub(super) fn record(&mut self, k: usize, up: bool, gain: f64) {
        if up {
            self.per[k].2 += gain;
            self.per[k].3 += 1;
        } else {
            self.per[k].0 += gain;
            self.per[k].1 += 1;
        }
        self.tot[usize::from(up)].0 += gain;
        self.tot[usize::from(up)].1 += 1;
        for d in 0..2 {
            let (sm, c) = self.tot[d];
            let a = if c > 0 { sm / c as f64 } else { 1.0 };
            if d == 0 {
                self.avg.0 = a;
            } else {
                self.avg.1 = a;
            }
        }
    }

    /// Product score of the estimated gains down and up of binary `k` at relaxed value `f`.
    fn score(&self, k: usize, f: f64) -> f64 {
        let est = |sum: f64, cnt: u32, avg: f64| {
            if cnt > 0 {
                sum / cnt as f64
            } else {
                avg
            }
        };
        let pc = self.per[k];
        let dn = est(pc.0, pc.1, self.avg.0) * f;
        let up = est(pc.2, pc.3, self.avg.1) * (1.0 - f);
        dn.max(1e-9) * up.max(1e-9)
    }
}

/// Buffers of the branching choice (kept across nodes).
#[derive(Debug, Clone, Default)]
pub(super) struct BranchScratch {
    ws: Vec<ActiveConstraint>,
    /// Per variable: in an active row of the relaxation (all false between calls).
    active_var: Vec<bool>,
}

impl BranchScratch {
    pub(super) fn new(n: usize) -> Self {
        BranchScratch {
            ws: Vec::new(),
            active_var: vec![false; n],
        }
    }
}

impl MiqpSolver {
    /// The binary to branch on at relaxed point `x` (`None`: every free binary is integral),
    /// and the largest deviation from integrality of a free binary. `hard` is the first binary
    /// the rounding could not place.
    pub(super) fn branch_candidate(
        &self,
        ctx: &Ctx,
        fix: &[i8],
        x: &[f64],
        hard: Option<usize>,
        pc: &Pseudocosts,
        bs: &mut BranchScratch,
    ) -> (Option<usize>, f64) {
        let s = &self.settings;
        let n = ctx.lb.len();
        // binaries in an active row of the relaxation: where the rounding succeeds (or is
        // off), branching on one of them moves the bound; a binary that no active row holds
        // gives two children with the same bound
        let use_active = match s.branching {
            Branching::EarliestIndex => hard.is_none_or(|h| fix[h] >= 0),
            Branching::Pseudocost => true,
            Branching::MostFractional => false,
        };
        if use_active {
            self.qp.working_set_into(&mut bs.ws);
            for c in &bs.ws {
                if c.row >= n {
                    for &j in ctx.row_vars(c.row - n) {
                        bs.active_var[j] = true;
                    }
                }
            }
        }
        let mut branch: Option<usize> = None;
        let mut first_active: Option<usize> = None;
        let mut best_frac = -1.0;
        let mut max_dev = 0.0f64;
        for (k, &j) in ctx.bins.iter().enumerate() {
            if fix[k] >= 0 {
                continue;
            }
            let dev = (x[j] - x[j].round()).abs();
            max_dev = max_dev.max(dev);
            if dev <= s.int_tol {
                continue;
            }
            match s.branching {
                Branching::EarliestIndex => {
                    if !use_active {
                        branch = Some(hard.filter(|&h| fix[h] < 0).unwrap_or(k));
                        break;
                    }
                    if branch.is_none() {
                        branch = Some(k);
                    }
                    if bs.active_var[j] {
                        first_active = Some(k);
                        break;
                    }
                }
                Branching::MostFractional => {
                    if dev > best_frac {
                        best_frac = dev;
                        branch = Some(k);
                    }
                }
                Branching::Pseudocost => {
                    if branch.is_none() {
                        branch = Some(k);
                    }
                    if bs.active_var[j] || hard == Some(k) {
                        let score = pc.score(k, x[j].clamp(0.0, 1.0));
                        if score > best_frac {
                            best_frac = score;
                            first_active = Some(k);
                        }
                    }
                }
            }
        }
        if use_active {
            for c in &bs.ws {
                if c.row >= n {
                    for &j in ctx.row_vars(c.row - n) {
                        bs.active_var[j] = false;
                    }
                }
            }
            if first_active.is_some() {
                branch = first_active;
            }
        }
        (branch, max_dev)
    }

    /// The least integral free binary (where polishing an integral-looking point failed).
    pub(super) fn most_influential(ctx: &Ctx, fix: &[i8], x: &[f64]) -> Option<usize> {
        let mut branch = None;
        let mut worst = -1.0;
        for (k, &j) in ctx.bins.iter().enumerate() {
            if fix[k] >= 0 {
                continue;
            }
            let (c0, c1) = (ctx.cols.ptr[j], ctx.cols.ptr[j + 1]);
            let amax = ctx.cols.val[c0..c1]
                .iter()
                .fold(1.0f64, |m, a| m.max(a.abs()));
            let effect = (x[j] - x[j].round()).abs() * amax;
            if effect > worst {
                worst = effect;
                branch = Some(k);
            }
        }
        branch
    }
}
