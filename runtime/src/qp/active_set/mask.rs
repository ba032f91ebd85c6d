//! Fixed-variable substitution: decoupled variables with equal bounds (fixed binaries) leave the
//! LDP; their columns leave every row, whose bounds absorb the fixed part.

use super::*;

impl ActiveSetSolver {
    /// Lazy mask update before a solve: a masked variable whose bounds differ now forces a new
    /// mask; newly fixed variables join the mask only once there are more than a few of them
    /// (until then they enter the working set as equality rows, which keeps the factors of a
    /// hot start). True when the mask changed (the factors must be rebuilt).
    pub(super) fn update_mask_lazy(&mut self) -> bool {
        let mut pending = 0usize;
        for j in 0..self.prob.n {
            let fixed = !self.fac.coupled[j]
                && self.prob.norm[j] > 0.0
                && self.prob.lo[j] == self.prob.hi[j];
            if self.mask.masked[j] && !fixed {
                return self.update_mask();
            }
            if fixed && !self.mask.masked[j] {
                pending += 1;
            }
        }
        if pending > 16 {
            return self.update_mask();
        }
        false
    }

    /// Recompute the substitution mask from the current bounds; true when it changed.
    pub(super) fn update_mask(&mut self) -> bool {
        let mut changed = false;
        self.mask.masked_list.clear();
        for j in 0..self.prob.n {
            let mk = !self.fac.coupled[j]
                && self.prob.norm[j] > 0.0
                && self.prob.lo[j] == self.prob.hi[j];
            if mk != self.mask.masked[j] {
                changed = true;
                self.mask.masked[j] = mk;
                // its rows' `effz` may change: the next pack redoes them
                if self.fac.grp.pk.valid {
                    self.fac.grp.pk.flipped.push(j);
                }
            }
            if mk {
                self.mask.masked_list.push(j);
            }
        }
        changed
    }

    /// With `dlo`, `dhi` fresh: the fixed coordinates of the masked variables, the shifted
    /// bounds of the rows that contain them, and the rows left without a free coefficient
    /// (a violated one makes the problem infeasible).
    pub(super) fn apply_mask(&mut self) -> Result<(), LdpStatus> {
        let n = self.prob.n;
        self.mask.fix_energy = 0.0;
        for &j in &self.mask.masked_list {
            self.mask.ufix[j] = self.sc.dlo[j];
            self.mask.fix_energy += self.mask.ufix[j] * self.mask.ufix[j];
        }
        if self.mask.masked_list.is_empty() {
            for &r in &self.prob.live {
                self.mask.effz[r] = false;
            }
            return Ok(());
        }
        self.mask.free_cnt.copy_from_slice(&self.fac.nnz_row);
        for &j in &self.mask.masked_list {
            let uj = self.mask.ufix[j];
            for t in self.fac.mcols.ptr[j]..self.fac.mcols.ptr[j + 1] {
                let r = self.fac.mcols.idx[t];
                let sh = self.fac.mcols.val[t] * uj;
                self.sc.dlo[r] -= sh;
                self.sc.dhi[r] -= sh;
                self.mask.free_cnt[r] -= 1;
            }
        }
        let tol = self.settings.primal_tol;
        for &r in &self.prob.live {
            let z = self.mask.free_cnt[r] == 0;
            self.mask.effz[r] = z;
            if z && !(r < n && self.mask.masked[r]) && self.prob.norm[r] > 0.0 {
                // every coefficient substituted: a constant row, satisfied or infeasible
                if self.sc.dlo[r] > tol * (1.0 + self.sc.dlo[r].abs())
                    || self.sc.dhi[r] < -tol * (1.0 + self.sc.dhi[r].abs())
                {
                    return Err(LdpStatus::Infeasible);
                }
            }
        }
        Ok(())
    }

    /// Put the fixed coordinates of the masked variables into `u` (after an optimal LDP).
    pub(super) fn unmask_u(&mut self) {
        for &j in &self.mask.masked_list {
            self.sc.u[j] = self.mask.ufix[j];
        }
    }
}
