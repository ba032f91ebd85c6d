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
}

/// One pricing candidate: scaled bounds, scaled direction factor, direction, decoupled entries.
#[derive(Debug, Clone, Copy)]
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

    /// The packed pricing candidates for the current bounds (grouped rows only).
    pub(super) fn pack_candidates(&mut self) {
        let n = self.prob.n;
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
        gr.cand.clear();
        for &r in &self.prob.live {
            if self.mask.effz[r] || self.prob.norm[r] == 0.0 {
                continue;
            }
            let (lo, hi) = (self.prob.lo[r], self.prob.hi[r]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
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
                    continue;
                }
            }
            let inv = self.fac.inv_norm[r];
            gr.cand.push(PRow {
                slo: self.sc.slo[r],
                shi: self.sc.shi[r],
                s: if g != NONE { gr.sx[r] * inv } else { 0.0 },
                g: if g != NONE { g } else { 0 },
                r: r as u32,
                x0: gr.xent.ptr[r] as u32,
                x1: gr.xent.ptr[r + 1] as u32,
            });
        }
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
            let r = c.r as usize;
            if self.work.in_ws[r] || self.work.waived[r] {
                continue;
            }
            let mut axs = c.s * gr.tg[c.g as usize];
            for t in c.x0 as usize..c.x1 as usize {
                axs += gr.xxs[t] * x[gr.xent.idx[t]];
            }
            let vh = axs - c.shi;
            if vh > best {
                best = vh;
                br = r;
                bup = true;
            }
            let vl = c.slo - axs;
            if vl > best {
                best = vl;
                br = r;
                bup = false;
            }
        }
        (best, br, bup)
    }
}
