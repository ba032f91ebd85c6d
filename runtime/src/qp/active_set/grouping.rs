//! Row grouping (`RowGrouping`): rows whose coupled part is parallel share one direction, so that
//! pricing and new-row products cost one product per direction plus each row's decoupled entries.

use super::*;
use crate::sparse::Csr;

/// The grouped row representation (`RowGrouping`), built with the factorization.
#[derive(Debug, Clone, Default)]
pub(super) struct Groups {
    /// In use for the current factorization.
    pub(super) on: bool,
    /// Number of directions `G`, coupled variables `c` and their indices.
    pub(super) g: usize,
    pub(super) c: usize,
    pub(super) cidx: Vec<usize>,
    /// Per row (`n + m`): its direction (`NONE`: no coupled part), its scale in x-space
    /// (`A_r,C = sx_r gA_g`) and in the scaled LDP (`M_r,C = sm_r gM_g`).
    pub(super) grp: Vec<u32>,
    pub(super) sx: Vec<f64>,
    pub(super) sm: Vec<f64>,
    /// Directions in x-space (`G x c`, unit norm) and in LDP space `gM = gA R_CC^{-1}` (`G x c`).
    pub(super) ga: Vec<f64>,
    /// The x-space directions by their nonzeros (variable indices).
    pub(super) gsp: Csr,
    pub(super) gm: Vec<f64>,
    /// Gram matrix `gM gM'` (`G x G`).
    pub(super) gram: Vec<f64>,
    /// Decoupled entries per row: of `A` (bound rows: the unit entry) and of `M` (scaled).
    pub(super) xent: Csr,
    pub(super) dent: Csr,
    /// Scratch: per direction (`G`), per coupled variable (`c`).
    pub(super) tg: Vec<f64>,
    pub(super) tc: Vec<f64>,
    /// Decoupled x-space entries divided by the row norm (pricing works on scaled slacks).
    pub(super) xxs: Vec<f64>,
    /// The pricing candidates of the current solve, packed: rows that are neither zero nor free
    /// nor redundant over the variable box (every point of the box satisfies them, so the final
    /// point, which satisfies the box, does too).
    pub(super) cand: Vec<PRow>,
    /// Scratch: activity range of each direction over the box.
    pub(super) glo: Vec<f64>,
    pub(super) ghi: Vec<f64>,
    /// Per variable, the rows whose decoupled entries hold it (the transpose of `xent`, bound
    /// rows included): the rows whose pricing status a change of its bounds can change.
    pub(super) xcols: Csr,
    /// The last pack, for the next one to redo only the rows whose inputs changed.
    pub(super) pk: PackCache,
}

/// The state of the last [`pack_candidates`](ActiveSetSolver::pack_candidates): the bounds it
/// saw and each row's candidate. Valid while the factors, the live rows and the substitution
/// mask are those it was built for (each of them clears `valid` when it changes).
#[derive(Debug, Clone, Default)]
pub(super) struct PackCache {
    pub(super) valid: bool,
    /// Row bounds (`n + m`) at the last pack.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Per row: a live row, a candidate, and its packed form.
    live: Vec<bool>,
    is_cand: Vec<bool>,
    row: Vec<PRow>,
    /// Variables whose substitution (`Mask::masked`) changed since the last pack: the `effz`
    /// of their rows may have changed.
    pub(super) flipped: Vec<usize>,
    /// Scratch: rows to redo, and their marks (all false between packs).
    redo: Vec<usize>,
    mark: Vec<bool>,
}

/// One pricing candidate: scaled bounds, scaled direction factor, direction, decoupled entries.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct PRow {
    slo: f64,
    shi: f64,
    s: f64,
    g: u32,
    r: u32,
    x0: u32,
    x1: u32,
}

pub(super) const NONE: u32 = u32::MAX;

/// `out` = the pattern of `a` (rows over `ncol` columns) by columns (values left empty).
fn transpose(a: &Csr, ncol: usize, out: &mut Csr) {
    out.ptr.clear();
    out.ptr.resize(ncol + 1, 0);
    for &j in &a.idx {
        out.ptr[j + 1] += 1;
    }
    for j in 0..ncol {
        out.ptr[j + 1] += out.ptr[j];
    }
    out.idx.clear();
    out.idx.resize(a.idx.len(), 0);
    out.val.clear();
    let mut next = out.ptr[..ncol].to_vec();
    for r in 0..a.ptr.len().saturating_sub(1) {
        for &j in &a.idx[a.ptr[r]..a.ptr[r + 1]] {
            out.idx[next[j]] = r;
            next[j] += 1;
        }
    }
}

impl Groups {
    /// With the directions assigned: their sparse form, `gM = gA R_CC^{-1}`, the Gram matrix,
    /// the scaled decoupled entries and the scratch; grouping is on from here.
    fn finish(&mut self, rinv_c: &[f64], inv_norm: &[f64]) {
        let gr = self;
        let (g, c) = (gr.g, gr.c);
        let nrow = inv_norm.len();
        gr.gsp.ptr.clear();
        gr.gsp.idx.clear();
        gr.gsp.val.clear();
        gr.gsp.ptr.push(0);
        for k in 0..g {
            for (p, &v) in gr.ga[k * c..(k + 1) * c].iter().enumerate() {
                if v != 0.0 {
                    gr.gsp.idx.push(gr.cidx[p]);
                    gr.gsp.val.push(v);
                }
            }
            gr.gsp.ptr.push(gr.gsp.idx.len());
        }
        // gM = gA R^{-1} (R^{-1} upper triangular), then the Gram matrix
        gr.gm.clear();
        gr.gm.resize(g * c, 0.0);
        for k in 0..g {
            let a = &gr.ga[k * c..(k + 1) * c];
            let out = &mut gr.gm[k * c..(k + 1) * c];
            for (p, &ap) in a.iter().enumerate() {
                if ap != 0.0 {
                    let rrow = &rinv_c[p * c..(p + 1) * c];
                    for q in p..c {
                        out[q] += ap * rrow[q];
                    }
                }
            }
        }
        gr.gram.clear();
        gr.gram.resize(g * g, 0.0);
        for a in 0..g {
            for b in a..g {
                let v = dot(&gr.gm[a * c..(a + 1) * c], &gr.gm[b * c..(b + 1) * c]);
                gr.gram[a * g + b] = v;
                gr.gram[b * g + a] = v;
            }
        }
        gr.tg.clear();
        gr.tg.resize(g, 0.0);
        gr.tc.clear();
        gr.tc.resize(c, 0.0);
        gr.xxs.clear();
        for r in 0..nrow {
            let inv = inv_norm[r];
            for t in gr.xent.ptr[r]..gr.xent.ptr[r + 1] {
                gr.xxs.push(gr.xent.val[t] * inv);
            }
        }
        gr.glo.clear();
        gr.glo.resize(g, 0.0);
        gr.ghi.clear();
        gr.ghi.resize(g, 0.0);
        gr.pk.valid = false;
        gr.on = true;
    }
}

impl ActiveSetSolver {
    /// The grouped representation of the rows (`RowGrouping`), from the rows of `A`, the
    /// scaled rows `M` and `R^{-1}` of the coupled block (`rinv_c`, row-major `c x c`).
    pub(super) fn build_groups(&mut self, cidx: &[usize], rinv_c: &[f64]) {
        let (n, m) = (self.prob.n, self.prob.m);
        let nrow = n + m;
        let c = cidx.len();
        let mut gr = std::mem::take(&mut self.fac.grp);
        gr.on = false;
        gr.pk.valid = false;
        gr.g = 0;
        gr.c = c;
        gr.cidx.clear();
        gr.cidx.extend_from_slice(cidx);
        let mode = self.settings.row_grouping;
        let dense = !self.fac.mdense.is_empty() && mode == RowGrouping::Auto;
        if mode == RowGrouping::Never || dense || c == 0 {
            self.fac.grp = gr;
            return;
        }
        let mut pos = vec![usize::MAX; n];
        for (p, &i) in cidx.iter().enumerate() {
            pos[i] = p;
        }
        gr.grp.clear();
        gr.grp.resize(nrow, NONE);
        for v in [&mut gr.sx, &mut gr.sm] {
            v.clear();
            v.resize(nrow, 0.0);
        }
        gr.ga.clear();
        for v in [
            &mut gr.xent.ptr,
            &mut gr.xent.idx,
            &mut gr.dent.ptr,
            &mut gr.dent.idx,
        ] {
            v.clear();
        }
        gr.xent.val.clear();
        gr.dent.val.clear();
        gr.xent.ptr.push(0);
        gr.dent.ptr.push(0);
        let Some(coupled_rows) = self.assign_directions(&mut gr, &pos) else {
            self.fac.grp = gr;
            return;
        };
        let g = gr.g;
        // sharing pays when rows outnumber directions (products per direction are by their
        // nonzeros, so never more than the rows' own entries)
        if g == 0 || (mode == RowGrouping::Auto && 2 * g > coupled_rows) {
            self.fac.grp = gr;
            return;
        }
        gr.finish(rinv_c, &self.fac.inv_norm);
        transpose(&gr.xent, n, &mut gr.xcols);
        self.fac.grp = gr;
    }

    /// Give every row with a coupled part its direction (found by a hash of its normalised
    /// coupled entries), and split off the decoupled entries of `A` and `M`: the number of rows
    /// with a coupled part, or `None` past the limit on directions.
    fn assign_directions(&self, gr: &mut Groups, pos: &[usize]) -> Option<usize> {
        let (n, m) = (self.prob.n, self.prob.m);
        let nrow = n + m;
        let c = gr.c;
        // the Gram matrix is G x G: at most 8 MB
        let max_groups = 1024;
        let mut map: std::collections::HashMap<u64, Vec<u32>> = Default::default();
        let mut ent: Vec<(usize, f64)> = Vec::new();
        let mut coupled_rows = 0usize;
        for r in 0..nrow {
            ent.clear();
            if r < n {
                if self.fac.coupled[r] {
                    ent.push((pos[r], 1.0));
                } else {
                    gr.xent.idx.push(r);
                    gr.xent.val.push(1.0);
                }
            } else {
                for e in self.prob.a.ptr[r - n]..self.prob.a.ptr[r - n + 1] {
                    let (j, a) = (self.prob.a.idx[e], self.prob.a.val[e]);
                    if a == 0.0 {
                        continue;
                    }
                    if self.fac.coupled[j] {
                        ent.push((pos[j], a));
                    } else {
                        gr.xent.idx.push(j);
                        gr.xent.val.push(a);
                    }
                }
            }
            gr.xent.ptr.push(gr.xent.idx.len());
            for t in self.fac.mrows.ptr[r]..self.fac.mrows.ptr[r + 1] {
                let j = self.fac.mrows.idx[t];
                if !self.fac.coupled[j] {
                    gr.dent.idx.push(j);
                    gr.dent.val.push(self.fac.mrows.val[t]);
                }
            }
            gr.dent.ptr.push(gr.dent.idx.len());
            if ent.is_empty() || self.prob.norm[r] == 0.0 {
                continue;
            }
            coupled_rows += 1;
            ent.sort_unstable_by_key(|e| e.0);
            let nrm = ent.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
            let sc = if ent[0].1 < 0.0 { -nrm } else { nrm };
            // key: positions and entries rounded to 2^-30; candidates are compared exactly
            // (to 1e-14), so rounding only decides which candidates are looked at
            let mut key = 0x9e37_79b9_7f4a_7c15u64;
            for &(p, a) in &ent {
                let q = ((a / sc) * (1u64 << 30) as f64).round() as i64 as u64;
                for v in [p as u64, q] {
                    key = (key ^ v).wrapping_mul(0x100_0000_01b3).rotate_left(29);
                }
            }
            let cands = map.entry(key).or_default();
            let mut found = NONE;
            for &g in cands.iter() {
                let row = &gr.ga[g as usize * c..(g as usize + 1) * c];
                let nz = row.iter().filter(|v| **v != 0.0).count();
                if nz == ent.len() && ent.iter().all(|&(p, a)| (row[p] - a / sc).abs() <= 1e-14) {
                    found = g;
                    break;
                }
            }
            if found == NONE {
                if gr.g >= max_groups {
                    return None;
                }
                found = gr.g as u32;
                cands.push(found);
                let base = gr.ga.len();
                gr.ga.resize(base + c, 0.0);
                for &(p, a) in &ent {
                    gr.ga[base + p] = a / sc;
                }
                gr.g += 1;
            }
            gr.grp[r] = found;
            gr.sx[r] = sc;
            gr.sm[r] = sc / self.prob.norm[r];
        }
        Some(coupled_rows)
    }

    /// The packed pricing candidates for the current bounds (grouped rows only). After a pack
    /// for the same factors, live rows and mask, only the rows whose inputs changed are redone
    /// (a node's second solve changes none; a child node changes a few binaries): the rows
    /// holding a decoupled variable whose bounds changed, and rows whose own bounds changed. A
    /// changed bound of a coupled variable changes the directions' ranges: a full pack.
    pub(super) fn pack_candidates(&mut self) {
        if !self.repack_changed() {
            self.pack_all();
        }
    }

    /// The full pack: every direction's activity range and every live row.
    fn pack_all(&mut self) {
        let nr = self.prob.n + self.prob.m;
        let gr = &mut self.fac.grp;
        for g in 0..gr.g {
            let (mut lo, mut hi) = (0.0, 0.0);
            for t in gr.gsp.ptr[g]..gr.gsp.ptr[g + 1] {
                let (j, a) = (gr.gsp.idx[t], gr.gsp.val[t]);
                let (l, h) = (self.prob.lo[j], self.prob.hi[j]);
                if a > 0.0 {
                    lo += a * l;
                    hi += a * h;
                } else {
                    lo += a * h;
                    hi += a * l;
                }
            }
            gr.glo[g] = lo;
            gr.ghi[g] = hi;
        }
        let mut pk = std::mem::take(&mut self.fac.grp.pk);
        pk.lo.clear();
        pk.lo.extend_from_slice(&self.prob.lo);
        pk.hi.clear();
        pk.hi.extend_from_slice(&self.prob.hi);
        for v in [&mut pk.live, &mut pk.is_cand, &mut pk.mark] {
            v.clear();
            v.resize(nr, false);
        }
        pk.row.clear();
        pk.row.resize(nr, PRow::default());
        let mut cand = std::mem::take(&mut self.fac.grp.cand);
        cand.clear();
        for &r in &self.prob.live {
            pk.live[r] = true;
            if let Some(c) = self.candidate(r) {
                pk.is_cand[r] = true;
                pk.row[r] = c;
                cand.push(c);
            }
        }
        pk.flipped.clear();
        pk.valid = true;
        self.fac.grp.pk = pk;
        self.fac.grp.cand = cand;
    }

    /// The incremental pack; false (nothing done) when a full one is needed.
    fn repack_changed(&mut self) -> bool {
        let n = self.prob.n;
        let nr = n + self.prob.m;
        let mut pk = std::mem::take(&mut self.fac.grp.pk);
        if !pk.valid || pk.lo.len() != nr {
            self.fac.grp.pk = pk;
            return false;
        }
        pk.redo.clear();
        // the rows whose bounds differ from the last pack's: among those listed as changed
        // since then, or among all
        let all = self.prob.changed_all;
        let listed = if all { nr } else { self.prob.changed.len() };
        for p in 0..listed {
            let r = if all { p } else { self.prob.changed[p] };
            let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
            if !pk.mark[r]
                && (lo.to_bits() != pk.lo[r].to_bits() || hi.to_bits() != pk.hi[r].to_bits())
            {
                if r < n && self.fac.coupled[r] {
                    for &q in &pk.redo {
                        pk.mark[q] = false;
                    }
                    self.fac.grp.pk = pk;
                    return false;
                }
                pk.mark[r] = true;
                pk.redo.push(r);
            }
        }
        for p in 0..pk.flipped.len() {
            let j = pk.flipped[p];
            if j < n && !pk.mark[j] {
                pk.mark[j] = true;
                pk.redo.push(j);
            }
        }
        pk.flipped.clear();
        if pk.redo.is_empty() {
            self.fac.grp.pk = pk;
            return true;
        }
        // the changed rows, and the rows holding a changed variable
        let changed = pk.redo.len();
        for p in 0..changed {
            let j = pk.redo[p];
            if j < n {
                let xc = &self.fac.grp.xcols;
                for &q in &xc.idx[xc.ptr[j]..xc.ptr[j + 1]] {
                    if !pk.mark[q] {
                        pk.mark[q] = true;
                        pk.redo.push(q);
                    }
                }
            }
        }
        let mut moved = false;
        for p in 0..pk.redo.len() {
            let r = pk.redo[p];
            pk.mark[r] = false;
            pk.lo[r] = self.prob.lo[r];
            pk.hi[r] = self.prob.hi[r];
            if !pk.live[r] {
                continue;
            }
            let c = self.candidate(r);
            let now = c.unwrap_or_default();
            if c.is_some() != pk.is_cand[r] || (c.is_some() && now != pk.row[r]) {
                moved = true;
                pk.is_cand[r] = c.is_some();
                pk.row[r] = now;
            }
        }
        if moved {
            let cand = &mut self.fac.grp.cand;
            cand.clear();
            for &r in &self.prob.live {
                if pk.is_cand[r] {
                    cand.push(pk.row[r]);
                }
            }
        }
        self.fac.grp.pk = pk;
        true
    }

    /// Row `r` as a pricing candidate for the current bounds (the directions' ranges `glo`,
    /// `ghi` current), or `None`: a zero, substituted-away, free or (over the box) redundant row.
    fn candidate(&self, r: usize) -> Option<PRow> {
        let n = self.prob.n;
        let gr = &self.fac.grp;
        if self.mask.effz[r] || self.prob.norm[r] == 0.0 {
            return None;
        }
        let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
        if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
            return None;
        }
        let g = gr.grp[r];
        if r >= n && lo != hi {
            // activity range over the box (NaN from inf - inf never passes the tests)
            let (mut amin, mut amax) = (0.0, 0.0);
            if g != NONE {
                let sx = gr.sx[r];
                let (a, b) = (sx * gr.glo[g as usize], sx * gr.ghi[g as usize]);
                amin += a.min(b);
                amax += a.max(b);
            }
            for t in gr.xent.ptr[r]..gr.xent.ptr[r + 1] {
                let (j, a) = (gr.xent.idx[t], gr.xent.val[t]);
                let (l, h) = (a * self.prob.lo[j], a * self.prob.hi[j]);
                amin += l.min(h);
                amax += l.max(h);
            }
            let scale = 1.0 + amin.abs().max(amax.abs());
            let ok_hi = hi == f64::INFINITY || amax <= hi - 1e-9 * scale;
            let ok_lo = lo == f64::NEG_INFINITY || amin >= lo + 1e-9 * scale;
            if ok_hi && ok_lo {
                return None;
            }
        }
        let inv = self.fac.inv_norm[r];
        Some(PRow {
            slo: self.sc.slo[r],
            shi: self.sc.shi[r],
            s: if g != NONE { gr.sx[r] * inv } else { 0.0 },
            g: if g != NONE { g } else { 0 },
            r: r as u32,
            x0: gr.xent.ptr[r] as u32,
            x1: gr.xent.ptr[r + 1] as u32,
        })
    }

    /// `most_violated_x` on grouped rows: one product per direction, then per row its scale
    /// times that product plus its decoupled entries.
    pub(super) fn most_violated_grouped(&mut self, tol: f64) -> (f64, usize, bool) {
        let gr = &mut self.fac.grp;
        for g in 0..gr.g {
            let mut s = 0.0;
            for t in gr.gsp.ptr[g]..gr.gsp.ptr[g + 1] {
                s += gr.gsp.val[t] * self.sc.x[gr.gsp.idx[t]];
            }
            gr.tg[g] = s;
        }
        let gr = &self.fac.grp;
        let x = &self.sc.x;
        let mut best = tol;
        let mut br = usize::MAX;
        let mut bup = true;
        for c in &gr.cand {
            let (x0, x1) = (c.x0 as usize, c.x1 as usize);
            let mut axs = c.s * gr.tg[c.g as usize];
            for (&a, &j) in gr.xxs[x0..x1].iter().zip(&gr.xent.idx[x0..x1]) {
                axs += a * x[j];
            }
            let (vh, vl) = (axs - c.shi, c.slo - axs);
            // members of the working set (and waived rows) are skipped only when they would
            // win: a rare test instead of one per row
            let (v, up) = if vl > vh { (vl, false) } else { (vh, true) };
            if v > best {
                let r = c.r as usize;
                if self.work.in_ws[r] || self.work.waived[r] {
                    continue;
                }
                best = v;
                br = r;
                bup = up;
            }
        }
        (best, br, bup)
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use crate::sparse::Csr;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    /// A problem whose rows share few directions on `c` coupled variables, with decoupled
    /// `[0, 1]` variables beside them: `(n, H column-major, f, A)`.
    fn grouped_problem(rng: &mut SmallRng, c: usize, d: usize) -> (usize, Vec<f64>, Vec<f64>, Csr) {
        let n = c + d;
        let mut h = vec![0.0; n * n];
        for i in 0..c {
            h[i * n + i] = 2.0 + rng.random::<f64>();
            if i + 1 < c {
                h[i * n + i + 1] = 0.3;
                h[(i + 1) * n + i] = 0.3;
            }
        }
        for j in c..n {
            h[j * n + j] = 0.01 + rng.random::<f64>();
        }
        let f: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
        let dirs: Vec<Vec<f64>> = (0..3)
            .map(|_| (0..c).map(|_| rng.random::<f64>() - 0.5).collect())
            .collect();
        let mut a = Csr::default();
        a.clear();
        for r in 0..6 * c + d {
            let k = r % 3;
            let s = 0.5 + rng.random::<f64>();
            for (q, &v) in dirs[k].iter().enumerate() {
                a.push(q, s * v);
            }
            let mut js: Vec<usize> = (0..rng.random_range(0..=3))
                .map(|_| rng.random_range(c..n))
                .collect();
            js.sort_unstable();
            js.dedup();
            for j in js {
                a.push(j, 4.0 * (rng.random::<f64>() - 0.5));
            }
            a.end_row();
        }
        (n, h, f, a)
    }

    /// A solver with a [`grouped_problem`] loaded, the coupled variables in `[-2, 2]`, the
    /// decoupled ones in `[0, 1]`, the rows in about `[-3, 3]`: `(solver, n, m)`.
    fn loaded(
        rng: &mut SmallRng,
        c: usize,
        d: usize,
        settings: ActiveSetSettings,
    ) -> (ActiveSetSolver, usize, usize) {
        let (n, h, f, a) = grouped_problem(rng, c, d);
        let m = a.rows();
        let mut s = ActiveSetSolver::new(settings);
        assert!(s.load_sparse(n, &h, &f, &a));
        for j in 0..n {
            let (l, u) = if j < c { (-2.0, 2.0) } else { (0.0, 1.0) };
            s.set_row_bounds(j, l, u);
        }
        for r in n..n + m {
            s.set_row_bounds(r, -3.0 - rng.random::<f64>(), 3.0 + rng.random::<f64>());
        }
        (s, n, m)
    }

    /// The incremental pack (and the scaled bounds of the changed rows) equals a full one after
    /// every solve of a sequence that changes the bounds of decoupled and coupled variables and
    /// of rows (a few, or more than the change list holds), fixes binaries (which changes the
    /// substitution mask) and restricts the rows.
    #[test]
    fn incremental_pack_equals_a_full_pack() {
        let mut rng = SmallRng::seed_from_u64(11);
        let mut incremental = 0;
        for _ in 0..30 {
            let (c, d) = (rng.random_range(2..6), rng.random_range(4..40));
            let settings = ActiveSetSettings {
                row_grouping: RowGrouping::Always,
                ..Default::default()
            };
            let (mut s, n, m) = loaded(&mut rng, c, d, settings);
            for step in 0..40 {
                for _ in 0..rng.random_range(0..6) {
                    let r = rng.random_range(0..n + m);
                    let (l, u) = if r < c {
                        (-1.0 - rng.random::<f64>(), 1.0 + rng.random::<f64>())
                    } else if r < n {
                        match rng.random_range(0..3) {
                            0 => (0.0, 0.0),
                            1 => (1.0, 1.0),
                            _ => (0.0, 1.0),
                        }
                    } else if rng.random_bool(0.2) {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        let w = 0.05 + 3.0 * rng.random::<f64>();
                        (-w, w * rng.random::<f64>())
                    };
                    s.set_row_bounds(r, l, u);
                }
                if step == 20 {
                    s.restrict_rows();
                }
                if step == 30 {
                    // more changes than the list holds
                    for r in n..n + m {
                        let (l, u) = (s.prob.lo[r], s.prob.hi[r]);
                        s.set_row_bounds(r, l - 0.1, u + 0.1);
                    }
                }
                if (step == 10 || step == 11) && d >= 20 {
                    // ten fixings stay pending (equality rows); ten more turn them all into
                    // substitutions, the first ten without a change of their bounds
                    let first = if step == 10 { c } else { c + 10 };
                    for j in first..first + 10 {
                        let v = f64::from(u8::from(rng.random_bool(0.5)));
                        s.set_row_bounds(j, v, v);
                    }
                }
                if s.fac.grp.pk.valid {
                    incremental += 1;
                }
                s.solve_rows(f64::INFINITY);
                if !s.fac.grp.on || !s.fac.grp.pk.valid {
                    continue;
                }
                // from scratch: every row's scaled bounds, then a full pack
                let mut full = s.clone();
                full.prob.changed_all = true;
                full.refresh_d();
                full.fac.grp.pk.valid = false;
                full.pack_candidates();
                assert_eq!(s.fac.grp.cand, full.fac.grp.cand, "step {step}");
            }
        }
        assert!(incremental > 500, "{incremental}");
    }

    /// The cached `M v` updated for re-centered binaries (`update_v_decoupled`) stays equal to
    /// a full computation along a sequence of solves, re-centerings and bound changes.
    #[test]
    fn updated_m_v_equals_a_full_computation() {
        let mut rng = SmallRng::seed_from_u64(12);
        let mut updates = 0;
        for _ in 0..30 {
            let (c, d) = (rng.random_range(1..5), rng.random_range(2..30));
            let (mut s, n, _) = loaded(&mut rng, c, d, ActiveSetSettings::default());
            let binary: Vec<bool> = (0..n).map(|j| j >= c).collect();
            for _ in 0..100 {
                let j = rng.random_range(c..n);
                let v = f64::from(u8::from(rng.random_bool(0.5)));
                let (l, u) = if rng.random_bool(0.5) {
                    (v, v)
                } else {
                    (0.0, 1.0)
                };
                s.set_row_bounds(j, l, u);
                if s.solve_rows(f64::INFINITY) != LdpStatus::Optimal {
                    s.uncenter();
                    continue;
                }
                s.recenter_binaries(&binary);
                let before = s.sc.mv_updates;
                s.refresh_d();
                updates += usize::from(s.sc.mv_updates > before);
                let mut full = s.clone();
                full.sc.mv_valid = false;
                full.refresh_d();
                for &r in &s.prob.live {
                    let (a, b) = (s.sc.mv[r], full.sc.mv[r]);
                    assert!(
                        (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                        "row {r}: {a} vs {b}"
                    );
                }
                assert_eq!(s.sc.v, full.sc.v);
            }
        }
        assert!(updates > 1000, "{updates}");
    }
}
