//! The depth-first search over the binaries. At every node the rows propagate bounds over the
//! box of all variables (a row that cannot hold, or a variable whose bounds cross, drops the
//! node); where the subtree is large the LP relaxation (free binaries in [0, 1]) must be
//! feasible too. Full assignments go to [`super::leaf::build`].
//!
//! Order: the binary auxiliaries d first, then Boolean states and inputs. The d are mostly
//! functions of (x, u) that the rows prune early; Boolean inputs are often free, and branching
//! on them last keeps the part of the tree with LPs narrow.

use super::leaf::{self, Cache};
use super::{Binary, LpRole, Options, PwaError, Region};
use crate::lp::{Lp, LpOutcome};
use crate::mld::{Mld, VecKind};

/// Subtrees with at least this many binaries left get the LP relaxation test; below it,
/// propagation alone (the leaves are tested exactly anyway).
const LP_MIN_REMAINING: usize = 8;

/// The search state. Variables: `v = [x; u; d; z]`.
pub(super) struct Search<'a> {
    mld: &'a Mld,
    bins: &'a [Binary],
    opts: &'a Options,
    /// Indices into `bins`, in branching order.
    order: Vec<usize>,
    /// Rows `a'v <= b` of the MLD (sparse).
    rows: Vec<(Vec<(usize, f64)>, f64)>,
    /// Rows in which each variable appears.
    col_rows: Vec<Vec<usize>>,
    binary: Vec<bool>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    cache: Cache,
    /// Search nodes tested.
    pub nodes: usize,
    /// Full assignments tested.
    pub leaves: usize,
    /// Full assignments without a region.
    pub empty_leaves: usize,
    /// LPs solved.
    pub lps: usize,
    /// Regions found.
    pub regions: Vec<Region>,
}

impl<'a> Search<'a> {
    pub(super) fn new(mld: &'a Mld, bins: &'a [Binary], opts: &'a Options) -> Self {
        let (nx, nu, nd) = (mld.nx, mld.nu, mld.nd);
        let n = nx + nu + nd + mld.nz;
        let mut rows = Vec::with_capacity(mld.ne);
        for r in 0..mld.ne {
            let mut t = Vec::new();
            let blocks = [
                (&mld.E4, 0, -1.0),
                (&mld.E1, nx, -1.0),
                (&mld.E2, nx + nu, 1.0),
                (&mld.E3, nx + nu + nd, 1.0),
            ];
            for (m, off, sign) in blocks {
                for (j, &v) in m.row(r).iter().enumerate() {
                    if v != 0.0 {
                        t.push((off + j, sign * v));
                    }
                }
            }
            rows.push((t, mld.E5[r]));
        }
        let mut col_rows = vec![Vec::new(); n];
        for (i, (t, _)) in rows.iter().enumerate() {
            for &(j, _) in t {
                col_rows[j].push(i);
            }
        }
        let mut binary = vec![false; n];
        let mut lo = Vec::with_capacity(n);
        let mut hi = Vec::with_capacity(n);
        for (nr, l, h) in [(mld.nxr, &mld.xl, &mld.xu), (mld.nur, &mld.ul, &mld.uu)] {
            for i in 0..l.len() {
                let boolean = i >= nr;
                binary[lo.len()] = boolean;
                lo.push(if boolean { 0.0 } else { l[i] });
                hi.push(if boolean { 1.0 } else { h[i] });
            }
        }
        for _ in 0..nd {
            binary[lo.len()] = true;
            lo.push(0.0);
            hi.push(1.0);
        }
        lo.extend(&mld.zl);
        hi.extend(&mld.zu);
        let mut order: Vec<usize> = (0..bins.len())
            .filter(|&k| bins[k].vec == VecKind::D)
            .collect();
        order.extend((0..bins.len()).filter(|&k| bins[k].vec != VecKind::D));
        Search {
            mld,
            bins,
            opts,
            order,
            rows,
            col_rows,
            binary,
            lo,
            hi,
            cache: Cache::default(),
            nodes: 0,
            leaves: 0,
            empty_leaves: 0,
            lps: 0,
            regions: Vec::new(),
        }
    }

    fn column(&self, b: Binary) -> usize {
        match b.vec {
            VecKind::X => b.index,
            VecKind::U => self.mld.nx + b.index,
            _ => self.mld.nx + self.mld.nu + b.index,
        }
    }

    /// Run the whole search; the regions come sorted by mode (in [`super::Pwa::binaries`]
    /// order, 0 before 1).
    pub(super) fn run(&mut self) -> Result<(), PwaError> {
        self.visit(0)?;
        self.regions.sort_by(|a, b| a.mode.cmp(&b.mode));
        Ok(())
    }

    fn visit(&mut self, depth: usize) -> Result<(), PwaError> {
        self.nodes += 1;
        if self.nodes > self.opts.max_nodes {
            return Err(PwaError::TooManyNodes {
                limit: self.opts.max_nodes,
                regions: self.regions.len(),
            });
        }
        let leaf = depth == self.order.len();
        let saved = (self.lo.clone(), self.hi.clone());
        let result = if !self.propagate() {
            if leaf {
                self.leaves += 1;
                self.empty_leaves += 1;
            }
            Ok(())
        } else if leaf {
            self.leaf()
        } else if self.order.len() - depth >= LP_MIN_REMAINING && !self.relaxation_feasible()? {
            Ok(())
        } else {
            self.branch(depth)
        };
        (self.lo, self.hi) = saved;
        result
    }

    fn branch(&mut self, depth: usize) -> Result<(), PwaError> {
        let col = self.column(self.bins[self.order[depth]]);
        let (lo, hi) = (self.lo[col], self.hi[col]);
        for val in [0.0, 1.0] {
            if val < lo || val > hi {
                continue; // propagation already ruled this value out
            }
            self.lo[col] = val;
            self.hi[col] = val;
            let r = self.visit(depth + 1);
            self.lo[col] = lo;
            self.hi[col] = hi;
            r?;
        }
        Ok(())
    }

    fn leaf(&mut self) -> Result<(), PwaError> {
        self.leaves += 1;
        let mode: Vec<bool> = self
            .bins
            .iter()
            .map(|&b| self.lo[self.column(b)] > 0.5)
            .collect();
        let built = leaf::build(
            self.mld,
            self.bins,
            &mode,
            self.opts,
            &mut self.cache,
            &mut self.lps,
        )?;
        match built {
            Some(r) => {
                if self.regions.len() >= self.opts.max_regions {
                    return Err(PwaError::TooManyRegions {
                        limit: self.opts.max_regions,
                        nodes: self.nodes,
                    });
                }
                self.regions.push(r);
            }
            None => self.empty_leaves += 1,
        }
        Ok(())
    }

    /// Bound propagation over every row, to a fixed point (at most 20 rounds per row):
    /// `false` when a row cannot hold or bounds cross.
    fn propagate(&mut self) -> bool {
        let mut queue: Vec<usize> = (0..self.rows.len()).collect();
        let mut queued = vec![true; self.rows.len()];
        let mut visits = vec![0u8; self.rows.len()];
        while let Some(r) = queue.pop() {
            queued[r] = false;
            visits[r] = visits[r].saturating_add(1);
            let Some(changed) = self.tighten_row(r) else {
                return false;
            };
            for j in changed {
                for &k in &self.col_rows[j] {
                    if !queued[k] && visits[k] < 20 {
                        queued[k] = true;
                        queue.push(k);
                    }
                }
            }
        }
        true
    }

    /// Tighten the bounds of the variables of row `r` from its least activity. `None` when
    /// the row cannot hold; else the variables whose bounds moved.
    fn tighten_row(&mut self, r: usize) -> Option<Vec<usize>> {
        let (t, b) = (&self.rows[r].0, self.rows[r].1);
        let tol = 1e-9 * (1.0 + b.abs());
        let mut least = 0.0;
        let mut infinite = 0;
        for &(j, a) in t {
            let v = (a * self.lo[j]).min(a * self.hi[j]);
            if v.is_finite() {
                least += v;
            } else {
                infinite += 1;
            }
        }
        if infinite == 0 && least > b + tol {
            return None;
        }
        if infinite > 1 {
            return Some(Vec::new());
        }
        let mut changed = Vec::new();
        for &(j, a) in t {
            let own = (a * self.lo[j]).min(a * self.hi[j]);
            let rest = if own.is_finite() {
                if infinite > 0 {
                    continue;
                }
                least - own
            } else {
                least
            };
            let bound = (b - rest) / a;
            if a > 0.0 {
                let mut nb = bound;
                if self.binary[j] {
                    nb = if nb < 1.0 - 1e-9 { 0.0 } else { 1.0 };
                }
                if nb < self.hi[j] - 1e-9 * (1.0 + self.hi[j].abs().min(1e12)) {
                    self.hi[j] = nb;
                    changed.push(j);
                }
            } else {
                let mut nb = bound;
                if self.binary[j] {
                    nb = if nb > 1e-9 { 1.0 } else { 0.0 };
                }
                if nb > self.lo[j] + 1e-9 * (1.0 + self.lo[j].abs().min(1e12)) {
                    self.lo[j] = nb;
                    changed.push(j);
                }
            }
            if self.lo[j] > self.hi[j] + 1e-9 * (1.0 + self.lo[j].abs()) {
                return None;
            }
        }
        Some(changed)
    }

    /// The LP relaxation over the current box is feasible.
    fn relaxation_feasible(&mut self) -> Result<bool, PwaError> {
        let n = self.lo.len();
        let mut lp = Lp::new(n);
        for (t, b) in &self.rows {
            lp.le(t.clone(), *b);
        }
        for j in 0..n {
            // propagated bounds may cross by round-off only
            let hi = self.hi[j].max(self.lo[j]);
            lp.bound(j, self.lo[j], hi);
        }
        self.lps += 1;
        match lp.minimize(&vec![0.0; n]) {
            LpOutcome::Optimal { .. } => Ok(true),
            LpOutcome::Infeasible => Ok(false),
            outcome => Err(PwaError::Solver {
                lp: LpRole::Relaxation,
                outcome,
            }),
        }
    }
}
