//! Bounds for decoupled binaries with `h/2 (x^2 - x)` in the objective: the Lagrangian bound of
//! the relaxation with `x^2 -> x`, and the re-centering that turns the next solves into proximal
//! steps on it.

use super::*;

impl ActiveSetSolver {
    /// A Lagrangian lower bound, from the multipliers of the last optimal solve, on the minimum
    /// over the current bounds of the problem in which every decoupled binary's square is
    /// replaced by itself (`x_j^2 = x_j` on {0, 1}: the same objective at every integer point,
    /// and on [0, 1] never below the loaded one). `binary[j]` marks the binaries. The
    /// decoupled binaries keep their box (a linear term is minimized at one end); every other
    /// variable is minimized freely with all working-set rows dualized. Used by
    /// branch-and-bound: where the loaded objective carries `c/2 (x^2 - x)` on binaries (zero
    /// at 0 and 1, `-c/8` at 1/2), this bound recovers what that term takes away at fractional
    /// binaries that no active row holds. `None` for a regularized (semidefinite) `H`.
    pub fn linearized_binary_bound(&mut self, binary: &[bool]) -> Option<f64> {
        let n = self.prob.n;
        if self.fac.prox != 0.0 || binary.len() != n {
            return None;
        }
        self.sc.lin_cost.clear();
        self.sc.lin_cost.resize(n, 0.0);
        let lin = |j: usize| binary[j] && !self.fac.coupled[j];
        // g = f + sum mu_r a_r, constant -sum mu_r b_r
        let mut g = std::mem::take(&mut self.sc.t2);
        g.clear();
        g.extend_from_slice(&self.prob.f);
        if self.sc.bound_f.len() == n {
            // re-centered (`recenter_binaries`): the loaded costs
            for j in 0..n {
                if lin(j) {
                    g[j] = self.sc.bound_f[j];
                }
            }
        }
        let mut cst = 0.0;
        for (i, &r) in self.work.ws.iter().enumerate() {
            let mut lam = self.work.lam[i];
            if !self.work.immut[i] {
                // rounding noise of the wrong sign is no multiplier
                lam = if self.work.up[i] {
                    lam.max(0.0)
                } else {
                    lam.min(0.0)
                };
            }
            let nr = self.prob.norm[r];
            if lam == 0.0 || nr == 0.0 {
                continue;
            }
            let mu = lam / nr;
            let b = if self.work.up[i] {
                self.prob.hi[r]
            } else {
                self.prob.lo[r]
            };
            if r < n {
                if lin(r) {
                    continue; // the box of a linearized binary stays a box
                }
                g[r] += mu;
            } else {
                for t in self.prob.a.ptr[r - n]..self.prob.a.ptr[r - n + 1] {
                    g[self.prob.a.idx[t]] += mu * self.prob.a.val[t];
                }
            }
            cst -= mu * b;
        }
        let mut lb = cst;
        let mut wq = std::mem::take(&mut self.sc.w);
        for j in 0..n {
            if lin(j) {
                let hjj = self.prob.h[j * n + j];
                let (lo, hi) = (self.prob.lo[j], self.prob.hi[j]);
                if lo == hi {
                    lb += 0.5 * hjj * lo * lo + g[j] * lo;
                } else {
                    let c = 0.5 * hjj + g[j];
                    lb += if c > 0.0 { c * lo } else { c * hi };
                    // flipping this binary to its other end adds |c| (hi - lo) to the bound
                    self.sc.lin_cost[j] = c * (hi - lo);
                }
            } else {
                // -1/2 g_Q' H_QQ^{-1} g_Q = -1/2 ||R^{-T} g_Q||^2
                let gj = g[j];
                if gj != 0.0 {
                    for t in self.fac.rinv.ptr[j]..self.fac.rinv.ptr[j + 1] {
                        wq[self.fac.rinv.idx[t]] += self.fac.rinv.val[t] * gj;
                    }
                }
            }
        }
        let mut q2 = 0.0;
        for v in wq.iter_mut() {
            q2 += *v * *v;
            *v = 0.0;
        }
        self.sc.w = wq;
        g.resize(n + 1, 0.0);
        self.sc.t2 = g;
        lb -= 0.5 * q2;
        lb.is_finite().then(|| lb - 1e-9 * (1.0 + lb.abs()))
    }

    /// Re-center the decoupled binaries' curvature at the current point (after an optimal
    /// solve): a decoupled binary with `h = H_jj` carries `h/2 (x^2 - x)` in the loaded
    /// objective (zero at 0 and 1, e.g. the regularization that makes `H` definite); its linear
    /// cost becomes that of `h/2 (x - x_k)^2` plus the cost of the linearized objective
    /// (`x^2 -> x`), so the next solve is one proximal-point step on the relaxation of the
    /// linearized objective. Until `uncenter` (or a new `load`), solves use the re-centered
    /// costs: their `ldp_objective` and cutoff are not bounds of the loaded problem, while
    /// `linearized_binary_bound` keeps using the loaded costs and stays a valid bound.
    pub fn recenter_binaries(&mut self, binary: &[bool]) {
        let n = self.prob.n;
        if binary.len() != n {
            return;
        }
        if self.sc.bound_f.len() != n {
            self.sc.bound_f.clear();
            self.sc.bound_f.extend_from_slice(&self.prob.f);
        }
        for j in 0..n {
            if binary[j] && !self.fac.coupled[j] {
                let h = self.prob.h[j * n + j];
                self.prob.f[j] = self.sc.bound_f[j] + 0.5 * h - h * self.sc.x[j];
            }
        }
    }

    /// Back to the loaded linear costs after `recenter_binaries` (no-op otherwise).
    pub fn uncenter(&mut self) {
        if self.sc.bound_f.len() == self.prob.n {
            self.prob.f.copy_from_slice(&self.sc.bound_f);
        }
        self.sc.bound_f.clear();
    }

    /// True between `recenter_binaries` and `uncenter`.
    pub fn is_centered(&self) -> bool {
        self.prob.have_data && self.sc.bound_f.len() == self.prob.n
    }

    /// After `linearized_binary_bound`: per variable, the linear coefficient (times the box
    /// width) of a free decoupled binary in that bound's Lagrangian (0 for the others). The
    /// bound rises by `|c_j|` where binary `j` is forced to the end its sign does not prefer
    /// (reduced-cost fixing).
    pub fn linearized_costs(&self) -> &[f64] {
        &self.sc.lin_cost
    }

    /// The objective of the last optimal solve from the LDP, `1/2 ||u||^2 - 1/2 ||v||^2`
    /// (O(n); exact for positive definite `H`, else falls back to `objective`).
    pub fn ldp_objective(&self) -> f64 {
        if self.fac.prox == 0.0 {
            0.5 * (dot(&self.sc.u, &self.sc.u) - dot(&self.sc.v, &self.sc.v))
        } else {
            self.objective()
        }
    }
}
