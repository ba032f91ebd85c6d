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
        for j in 0..self.n {
            let fixed = !self.coupled[j] && self.norm[j] > 0.0 && self.lo[j] == self.hi[j];
            if self.masked[j] && !fixed {
                return self.update_mask();
            }
            if fixed && !self.masked[j] {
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
        self.masked_list.clear();
        for j in 0..self.n {
            let mk = !self.coupled[j] && self.norm[j] > 0.0 && self.lo[j] == self.hi[j];
            if mk != self.masked[j] {
                changed = true;
                self.masked[j] = mk;
            }
            if mk {
                self.masked_list.push(j);
            }
        }
        changed
    }

    /// With `dlo`, `dhi` fresh: the fixed coordinates of the masked variables, the shifted
    /// bounds of the rows that contain them, and the rows left without a free coefficient
    /// (a violated one makes the problem infeasible).
    pub(super) fn apply_mask(&mut self) -> Result<(), LdpStatus> {
        let n = self.n;
        self.fix_energy = 0.0;
        for &j in &self.masked_list {
            self.ufix[j] = self.dlo[j];
            self.fix_energy += self.ufix[j] * self.ufix[j];
        }
        let nrow = n + self.m;
        if self.masked_list.is_empty() {
            self.effz.iter_mut().for_each(|v| *v = false);
            return Ok(());
        }
        self.free_cnt.copy_from_slice(&self.nnz_row);
        for &j in &self.masked_list {
            let uj = self.ufix[j];
            for t in self.cp[j]..self.cp[j + 1] {
                let r = self.crow[t];
                let sh = self.cval[t] * uj;
                self.dlo[r] -= sh;
                self.dhi[r] -= sh;
                self.free_cnt[r] -= 1;
            }
        }
        let tol = self.settings.primal_tol;
        for r in 0..nrow {
            let z = self.free_cnt[r] == 0;
            self.effz[r] = z;
            if z && !(r < n && self.masked[r]) && self.norm[r] > 0.0 {
                // every coefficient substituted: a constant row, satisfied or infeasible
                if self.dlo[r] > tol * (1.0 + self.dlo[r].abs())
                    || self.dhi[r] < -tol * (1.0 + self.dhi[r].abs())
                {
                    return Err(LdpStatus::Infeasible);
                }
            }
        }
        Ok(())
    }

    /// Put the fixed coordinates of the masked variables into `u` (after an optimal LDP).
    pub(super) fn unmask_u(&mut self) {
        for &j in &self.masked_list {
            self.u[j] = self.ufix[j];
        }
    }
}
