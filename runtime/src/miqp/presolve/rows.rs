//! Isolated variables, duplicate rows and the reduced problem's assembly.

use super::*;

impl<'a> Work<'a> {
    /// The merged coefficient of `j` in row `r` (rows are sorted by index).
    pub(super) fn coef(&self, r: usize, j: usize) -> f64 {
        let (st, en) = (self.rows.ptr[r], self.rows.ptr[r + 1]);
        match self.rows.idx[st..en].binary_search(&j) {
            Ok(k) => self.rows.val[st + k],
            Err(_) => 0.0,
        }
    }

    /// Remove free variables in no live row and without off-diagonal `P` entries to free
    /// variables, at their separable optimum.
    pub(super) fn remove_isolated(&mut self) {
        for j in 0..self.n {
            if self.fixed[j].is_some() {
                continue;
            }
            let in_row = self.cols.idx[self.cols.ptr[j]..self.cols.ptr[j + 1]]
                .iter()
                .any(|&r| self.alive[r]);
            if in_row {
                continue;
            }
            let Some(q) = self.separable_q(j) else {
                continue;
            };
            let d = self.diag[j];
            let (l, u) = (self.lb[j], self.ub[j]);
            let v = if self.binary[j] {
                Some(if 0.5 * d + q < 0.0 { 1.0 } else { 0.0 })
            } else if d > 0.0 {
                Some((-q / d).clamp(l, u))
            } else if d == 0.0 {
                if q > 0.0 {
                    l.is_finite().then_some(l)
                } else if q < 0.0 {
                    u.is_finite().then_some(u)
                } else {
                    Some(0.0f64.clamp(l, u))
                }
            } else {
                None
            };
            if let Some(v) = v {
                self.fix(j, v);
                self.stats.removed_isolated += 1;
            }
        }
        // fixing isolated variables touches no live row
        self.queue.clear();
    }

    /// The free part of row `r`: its first free coefficient and a hash of the support and
    /// the coefficients divided by the first one.
    pub(super) fn row_pattern(&self, r: usize) -> (f64, u64) {
        let mut first = 0.0;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            let (j, a) = (self.rows.idx[k], self.rows.val[k]);
            if self.fixed[j].is_some() {
                continue;
            }
            if first == 0.0 {
                first = a;
            }
            for w in [j as u64, (a / first).to_bits()] {
                h = (h ^ w).wrapping_mul(0x0000_0100_0000_01b3);
                h ^= h >> 29;
            }
        }
        (first, h)
    }

    /// Rows `r` and `r0` have the same free support and coefficients proportional with the
    /// factors `f` and `f0` (their first free coefficients).
    pub(super) fn same_pattern(&self, r0: usize, f0: f64, r: usize, f: f64) -> bool {
        let free = |r: usize| {
            (self.rows.ptr[r]..self.rows.ptr[r + 1])
                .filter(|&k| self.fixed[self.rows.idx[k]].is_none())
        };
        let mut a = free(r0);
        let mut b = free(r);
        loop {
            match (a.next(), b.next()) {
                (None, None) => return true,
                (Some(x), Some(y)) => {
                    if self.rows.idx[x] != self.rows.idx[y]
                        || (self.rows.val[x] / f0).to_bits() != (self.rows.val[y] / f).to_bits()
                    {
                        return false;
                    }
                }
                _ => return false,
            }
        }
    }

    /// Merge live rows with the same free support and proportional coefficients into the
    /// first of them (with the intersected bounds).
    pub(super) fn merge_duplicates(&mut self) -> Result<(), Infeasibility> {
        let m = self.alive.len();
        let mut pats: Vec<(u64, usize, f64)> = Vec::with_capacity(m);
        for r in 0..m {
            if self.alive[r] {
                let (f, h) = self.row_pattern(r);
                if f != 0.0 {
                    pats.push((h, r, f));
                }
            }
        }
        pats.sort_unstable_by(|x, y| x.0.cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut g = 0;
        while g < pats.len() {
            let mut e = g + 1;
            while e < pats.len() && pats[e].0 == pats[g].0 {
                e += 1;
            }
            for i in g + 1..e {
                let (_, r, f) = pats[i];
                for i0 in g..i {
                    let (_, r0, f0) = pats[i0];
                    if self.alive[r0] && self.same_pattern(r0, f0, r, f) {
                        self.merge_rows(r0, f0, r, f)?;
                        break;
                    }
                }
            }
            g = e;
        }
        Ok(())
    }

    /// Merge row `r` (free part `f / f0` times that of `r0`) into `r0`.
    pub(super) fn merge_rows(
        &mut self,
        r0: usize,
        f0: f64,
        r: usize,
        f: f64,
    ) -> Result<(), Infeasibility> {
        let cst0 = self.row_constant(r0);
        let cst = self.row_constant(r);
        let t = f / f0;
        let (lo, hi) = (self.rlo[r] - cst, self.rhi[r] - cst);
        // the free activity y0 of r0 satisfies lo <= t y0 <= hi
        let (l0, h0) = if t > 0.0 {
            (lo / t, hi / t)
        } else {
            (hi / t, lo / t)
        };
        let nl = (self.rlo[r0] - cst0).max(l0);
        let nh = (self.rhi[r0] - cst0).min(h0);
        let scale = 1.0 + finite_max(nl, nh);
        if nl > nh + self.s.tol * scale {
            return Err(Infeasibility::ContradictingMultiples {
                row: self.row_name(r0),
                other: self.row_name(r),
            });
        }
        let (nl, nh) = if nl > nh {
            let mid = 0.5 * (nl + nh);
            (mid, mid)
        } else {
            (nl, nh)
        };
        self.rlo[r0] = nl + cst0;
        self.rhi[r0] = nh + cst0;
        self.kill(r);
        if !self.inq[r0] {
            self.inq[r0] = true;
            self.queue.push(r0);
        }
        self.stats.duplicate_rows += 1;
        Ok(())
    }

    pub(super) fn row_constant(&self, r: usize) -> f64 {
        let mut cst = 0.0;
        for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
            if let Some(v) = self.fixed[self.rows.idx[k]] {
                cst += self.rows.val[k] * v;
            }
        }
        cst
    }

    pub(super) fn build(self, names: bool) -> Presolved {
        let p = self.p;
        let name = |s: &String| if names { s.clone() } else { String::new() };
        let n = self.n;
        let mut kept = Vec::new();
        let mut new_index = vec![usize::MAX; n];
        for j in 0..n {
            if self.fixed[j].is_none() {
                new_index[j] = kept.len();
                kept.push(j);
            }
        }
        let mut out = Miqp::new(name(&p.name));
        out.vars = kept
            .iter()
            .map(|&j| Variable {
                name: name(&p.vars[j].name),
                lb: self.lb[j],
                ub: self.ub[j],
                binary: self.binary[j],
            })
            .collect();
        out.q = kept.iter().map(|&j| p.q[j]).collect();
        let mut c = p.c;
        for j in 0..n {
            if let Some(v) = self.fixed[j] {
                c += p.q[j] * v;
            }
        }
        let mut quad = Vec::with_capacity(p.quad.len());
        for (&(i, j), &v) in &p.quad {
            if v == 0.0 {
                continue;
            }
            match (self.fixed[i], self.fixed[j]) {
                (Some(a), Some(b)) => {
                    c += if i == j { 0.5 * v * a * a } else { v * a * b };
                }
                (Some(a), None) => out.q[new_index[j]] += v * a,
                (None, Some(b)) => out.q[new_index[i]] += v * b,
                // new indices are increasing: the keys stay sorted and distinct
                (None, None) => quad.push(((new_index[i], new_index[j]), v)),
            }
        }
        out.quad = quad.into_iter().collect::<BTreeMap<_, _>>();
        out.c = c;
        let mut row_kept = Vec::new();
        for r in 0..self.alive.len() {
            if !self.alive[r] {
                continue;
            }
            let mut cst = 0.0;
            let mut coeffs = Vec::with_capacity(self.rows.ptr[r + 1] - self.rows.ptr[r]);
            for k in self.rows.ptr[r]..self.rows.ptr[r + 1] {
                let (j, a) = (self.rows.idx[k], self.rows.val[k]);
                match self.fixed[j] {
                    Some(v) => cst += a * v,
                    None => coeffs.push((new_index[j], a)),
                }
            }
            out.rows.push(Row {
                name: name(&p.rows[r].name),
                coeffs,
                lo: self.rlo[r] - cst,
                hi: self.rhi[r] - cst,
            });
            row_kept.push(r);
        }
        Presolved {
            problem: out,
            kept,
            value: self.fixed,
            row_kept,
            stats: self.stats,
            orig_binary: self.binary,
            indicators: self.indicators,
            aggregated: Vec::new(),
        }
    }
}
