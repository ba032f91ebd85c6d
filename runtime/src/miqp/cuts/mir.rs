//! Complemented mixed-integer rounding (c-MIR) cuts, after Marchand and Wolsey (2001),
//! "Aggregation and mixed integer rounding to solve MIPs", Oper. Res. 49(3).
//!
//! From a row `sum a_j x_j <= beta` (a side of a problem row, or an aggregation of rows that
//! eliminates continuous variables lying between their bounds): each continuous variable is
//! replaced by its distance `x'_j >= 0` to its closest bound at the relaxation's point, simple
//! (`lb`, `ub`) or variable (`x <= d + u y`, `x >= d + l y`, from two-entry rows with a binary);
//! binaries are complemented where they are above 1/2. With `s = -sum_{c_j < 0} c_j x'_j >= 0`
//! the row reads `sum g_k z_k <= beta' + s`, `z` binary, and divided by `delta > 0` its
//! mixed-integer rounding
//! `sum_k (floor(g_k/delta) + max(0, f_k - f0)/(1 - f0)) z_k - s/(delta (1 - f0)) <= floor(beta'/delta)`
//! (`f0 = frac(beta'/delta)`, `f_k = frac(g_k/delta)`) holds for every mixed-binary point of
//! the row. It is substituted back into the original variables. `delta` is tried among the
//! coefficients of fractional binaries, then halved, then complementations are flipped, each
//! kept when it raises the efficacy (violation over the Euclidean norm).

use super::super::Miqp;

/// Fractional parts of `beta'/delta` outside `[MIN_FRAC, MAX_FRAC]` give weak or badly scaled
/// cuts (SCIP's defaults).
const MIN_FRAC: f64 = 0.001;
const MAX_FRAC: f64 = 0.999;
/// `|beta'/delta|` above this leaves too few digits for its fractional part.
const MAX_SCALED_RHS: f64 = 1e6;
/// Complementations tried per cut (each costs a pass over the row).
const MAX_FLIPS: usize = 10;
/// Coefficients below this times the largest are removed (relaxed by their bounds; without a
/// finite bound the cut is dropped), so that a cut spans at most 1e6 in magnitude.
const TINY_COEF: f64 = 1e-6;

/// A cut `sum coeffs <= rhs` and its efficacy at the point it was separated from.
#[derive(Debug, Clone)]
pub(super) struct Cut {
    pub(super) coeffs: Vec<(usize, f64)>,
    pub(super) rhs: f64,
    pub(super) efficacy: f64,
}

impl Cut {
    /// The cut `coeffs <= rhs` (sorted by variable) if its efficacy at `x` is at least
    /// `min_eff`.
    pub(super) fn at(coeffs: Vec<(usize, f64)>, rhs: f64, x: &[f64], min_eff: f64) -> Option<Cut> {
        let act: f64 = coeffs.iter().map(|&(j, v)| v * x[j]).sum();
        let norm = coeffs.iter().map(|e| e.1 * e.1).sum::<f64>().sqrt();
        let efficacy = (act - rhs) / norm;
        (efficacy >= min_eff && efficacy.is_finite()).then_some(Cut {
            coeffs,
            rhs,
            efficacy,
        })
    }
}

/// `x = d + coef y` bounding a continuous variable from above (`Vub`) or below (`Vlb`).
#[derive(Debug, Clone, Copy)]
struct VarBound {
    bin: usize,
    coef: f64,
    d: f64,
}

/// How a continuous variable becomes `x' >= 0`.
#[derive(Debug, Clone, Copy)]
enum Sub {
    /// `x = lb + x'`
    Lb(f64),
    /// `x = ub - x'`
    Ub(f64),
    /// `x = d + l y + x'`
    Vlb(VarBound),
    /// `x = d + u y - x'`
    Vub(VarBound),
}

/// A row's merged coefficients and its sides `lo`, `hi`.
type SepRow = (Vec<(usize, f64)>, f64, f64);

/// The problem's rows and bounds as the separation reads them.
pub(super) struct Separator {
    n: usize,
    is_bin: Vec<bool>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    /// Rows merged (sorted by variable, no zeros), with their sides `(coefficients, lo, hi)`.
    rows: Vec<SepRow>,
    /// Per variable, the rows it is in.
    col_rows: Vec<Vec<usize>>,
    vlb: Vec<Vec<VarBound>>,
    vub: Vec<Vec<VarBound>>,
    /// Dense aggregation buffer and the variables it touches.
    agg: Vec<f64>,
    touched: Vec<usize>,
    in_touched: Vec<bool>,
    /// Row activities at the point being separated.
    act: Vec<f64>,
}

/// One separation's settings.
#[derive(Debug, Clone, Copy)]
pub(super) struct SepLimits {
    pub(super) max_aggregations: usize,
    /// Starting rows in a row that yield no cut end the round's separation.
    pub(super) max_fails: usize,
    pub(super) min_efficacy: f64,
}

impl Separator {
    pub(super) fn new(p: &Miqp) -> Self {
        let n = p.n();
        let (lb, ub) = p.var_bounds();
        let is_bin: Vec<bool> = p.vars.iter().map(|v| v.binary).collect();
        let mut rows = Vec::with_capacity(p.m());
        let mut col_rows = vec![Vec::new(); n];
        let mut vlb = vec![Vec::new(); n];
        let mut vub = vec![Vec::new(); n];
        let mut tmp = Vec::new();
        for (r, row) in p.rows.iter().enumerate() {
            crate::miqp::merge_coeffs(&row.coeffs, &mut tmp);
            tmp.retain(|e| e.1 != 0.0);
            for &(j, _) in &tmp {
                col_rows[j].push(r);
            }
            if let [(i, a), (k, b)] = tmp[..] {
                // `a x + b y` with one continuous and one binary: a variable bound of x
                let (j, a, k, b) = if is_bin[k] && !is_bin[i] {
                    (i, a, k, b)
                } else if is_bin[i] && !is_bin[k] {
                    (k, b, i, a)
                } else {
                    (usize::MAX, 0.0, 0, 0.0)
                };
                if j != usize::MAX {
                    for (side, upper_if_pos) in [(row.hi, true), (row.lo, false)] {
                        if side.is_finite() {
                            let vb = VarBound {
                                bin: k,
                                coef: -b / a,
                                d: side / a,
                            };
                            if (a > 0.0) == upper_if_pos {
                                vub[j].push(vb);
                            } else {
                                vlb[j].push(vb);
                            }
                        }
                    }
                }
            }
            rows.push((tmp.clone(), row.lo, row.hi));
        }
        Separator {
            n,
            is_bin,
            lb,
            ub,
            rows,
            col_rows,
            vlb,
            vub,
            agg: vec![0.0; n],
            touched: Vec::new(),
            in_touched: vec![false; n],
            act: Vec::new(),
        }
    }

    /// Cuts violated at `x`: c-MIR from the row sides with a fractional binary (directly or
    /// through a variable bound), tight ones first, aggregating up to `max_aggregations`
    /// further rows while no cut is found; `max_fails` starts in a row without a cut end it.
    pub(super) fn separate(&mut self, x: &[f64], lim: SepLimits) -> Vec<Cut> {
        let frac = |v: f64| v > 1e-6 && v < 1.0 - 1e-6;
        // a row yields a cut only through a fractional binary, its own or a variable bound's
        let fractional: Vec<bool> = (0..self.n)
            .map(|j| {
                if self.is_bin[j] {
                    frac(x[j])
                } else {
                    self.vub[j]
                        .iter()
                        .chain(&self.vlb[j])
                        .any(|vb| frac(x[vb.bin]))
                }
            })
            .collect();
        self.act.clear();
        self.act.extend(
            self.rows
                .iter()
                .map(|r| r.0.iter().map(|&(j, v)| v * x[j]).sum::<f64>()),
        );
        // row sides by slack at x (tight first), then by fractional entries (most first)
        let mut starts: Vec<(f64, usize, usize, f64)> = Vec::new();
        for r in 0..self.rows.len() {
            let nfrac = self.rows[r]
                .0
                .iter()
                .filter(|&&(j, _)| fractional[j])
                .count();
            if nfrac == 0 {
                continue;
            }
            for sigma in [1.0, -1.0] {
                let side = if sigma > 0.0 {
                    self.rows[r].2
                } else {
                    -self.rows[r].1
                };
                if side.is_finite() {
                    let slack = (side - sigma * self.act[r]).max(0.0) / (1.0 + side.abs());
                    starts.push((slack, usize::MAX - nfrac, r, sigma));
                }
            }
        }
        starts.sort_by(|a, b| {
            a.0.partial_cmp(&b.0)
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.1.cmp(&b.1))
        });
        let mut cuts = Vec::new();
        let mut fails = 0;
        for &(_, _, r, sigma) in &starts {
            match self.cut_from_row(r, sigma, x, lim) {
                Some(c) => {
                    cuts.push(c);
                    fails = 0;
                }
                None => {
                    fails += 1;
                    if fails >= lim.max_fails {
                        break;
                    }
                }
            }
        }
        cuts
    }

    fn clear_agg(&mut self) {
        for &j in &self.touched {
            self.agg[j] = 0.0;
            self.in_touched[j] = false;
        }
        self.touched.clear();
    }

    /// `agg += lambda * row r`; the right-hand side gains `lambda * side`.
    fn add_row(&mut self, r: usize, lambda: f64) {
        for &(j, a) in &self.rows[r].0 {
            if !self.in_touched[j] {
                self.in_touched[j] = true;
                self.touched.push(j);
            }
            self.agg[j] += lambda * a;
        }
    }

    fn cut_from_row(&mut self, r0: usize, sigma: f64, x: &[f64], lim: SepLimits) -> Option<Cut> {
        self.clear_agg();
        let mut used = vec![r0];
        self.add_row(r0, sigma);
        let mut beta = if sigma > 0.0 {
            self.rows[r0].2
        } else {
            -self.rows[r0].1
        };
        for step in 0..=lim.max_aggregations {
            if let Some(c) = self.cmir(beta, x, lim.min_efficacy) {
                return Some(c);
            }
            if step == lim.max_aggregations {
                break;
            }
            // eliminate the continuous variable farthest from its bounds by a row through it
            let Some((j, r, lambda, gain)) = self.aggregation_step(x, &used) else {
                break;
            };
            self.add_row(r, lambda);
            self.agg[j] = 0.0;
            beta += gain;
            used.push(r);
        }
        None
    }

    /// The next row to aggregate: `(eliminated variable, row, signed multiplier, what the
    /// right-hand side gains)`: the row's side `sigma a_r x <= side` (`side = hi` for
    /// `sigma = 1`, `-lo` for `-1`) times `lambda > 0`.
    fn aggregation_step(&self, x: &[f64], used: &[usize]) -> Option<(usize, usize, f64, f64)> {
        let mut pick: Option<(usize, f64)> = None;
        for &j in &self.touched {
            let a = self.agg[j];
            if self.is_bin[j] || a == 0.0 {
                continue;
            }
            let dist = self.bound_distance(j, x);
            if dist > 1e-6 * (1.0 + x[j].abs()) && pick.is_none_or(|(_, d)| dist > d) {
                pick = Some((j, dist));
            }
        }
        let (j, _) = pick?;
        let a = self.agg[j];
        // (row, signed multiplier, side gain, relative slack, length)
        let mut best: Option<(usize, f64, f64, f64, usize)> = None;
        for &r in &self.col_rows[j] {
            if used.contains(&r) {
                continue;
            }
            let (ref coeffs, lo, hi) = self.rows[r];
            let arj = coeffs.iter().find(|e| e.0 == j).map(|e| e.1).unwrap_or(0.0);
            if arj == 0.0 {
                continue;
            }
            // lambda * sigma * arj = -a with lambda > 0
            let sigma = if a * arj > 0.0 { -1.0 } else { 1.0 };
            let side = if sigma > 0.0 { hi } else { -lo };
            if !side.is_finite() {
                continue;
            }
            let slack = (side - sigma * self.act[r]).max(0.0) / (1.0 + side.abs());
            let better = match best {
                None => true,
                Some((_, _, _, s, len)) => {
                    slack < s - 1e-9 || (slack <= s + 1e-9 && coeffs.len() < len)
                }
            };
            if better {
                let lambda = a.abs() / arj.abs();
                best = Some((r, lambda * sigma, lambda * side, slack, coeffs.len()));
            }
        }
        let (r, signed_lambda, side_term, _, _) = best?;
        Some((j, r, signed_lambda, side_term))
    }

    /// Distance of continuous `x_j` from its closest (simple or variable) bound at `x`.
    fn bound_distance(&self, j: usize, x: &[f64]) -> f64 {
        self.closest_bound(j, x).map_or(f64::INFINITY, |b| b.1)
    }

    /// The bound of continuous `x_j` closest to `x_j` (variable bounds win ties), and its
    /// distance; `None` when `x_j` has no bound.
    fn closest_bound(&self, j: usize, x: &[f64]) -> Option<(Sub, f64)> {
        let xj = x[j];
        let mut best: Option<(Sub, f64)> = None;
        let mut consider = |s: Sub, d: f64, prefer: bool| {
            if d.is_finite() {
                let d = d.max(0.0);
                let take = match best {
                    None => true,
                    Some((_, bd)) => d < bd || (prefer && d <= bd),
                };
                if take {
                    best = Some((s, d));
                }
            }
        };
        consider(Sub::Lb(self.lb[j]), xj - self.lb[j], false);
        consider(Sub::Ub(self.ub[j]), self.ub[j] - xj, false);
        for &vb in &self.vlb[j] {
            consider(Sub::Vlb(vb), xj - (vb.d + vb.coef * x[vb.bin]), true);
        }
        for &vb in &self.vub[j] {
            consider(Sub::Vub(vb), vb.d + vb.coef * x[vb.bin] - xj, true);
        }
        best
    }

    /// The c-MIR cut of the aggregated row `agg x <= beta`, if one with at least
    /// `min_efficacy` is found.
    fn cmir(&self, beta: f64, x: &[f64], min_efficacy: f64) -> Option<Cut> {
        let mut t = Transformed {
            beta,
            ..Default::default()
        };
        for &j in &self.touched {
            let a = self.agg[j];
            if a == 0.0 {
                continue;
            }
            if self.is_bin[j] {
                t.add_bin(j, a);
                continue;
            }
            let (sub, _) = self.closest_bound(j, x)?;
            let (c, xp) = match sub {
                Sub::Lb(l) => {
                    t.beta -= a * l;
                    (a, x[j] - l)
                }
                Sub::Ub(u) => {
                    t.beta -= a * u;
                    (-a, u - x[j])
                }
                Sub::Vlb(vb) => {
                    t.beta -= a * vb.d;
                    t.add_bin(vb.bin, a * vb.coef);
                    (a, x[j] - vb.d - vb.coef * x[vb.bin])
                }
                Sub::Vub(vb) => {
                    t.beta -= a * vb.d;
                    t.add_bin(vb.bin, a * vb.coef);
                    (-a, vb.d + vb.coef * x[vb.bin] - x[j])
                }
            };
            t.cont.push((j, c, sub, xp));
        }
        if !t.beta.is_finite() {
            return None;
        }
        t.bins.retain(|b| b.1 != 0.0);
        if t.bins.is_empty() {
            return None;
        }
        for b in &mut t.bins {
            b.2 = x[b.0] > 0.5;
        }
        // delta among the coefficients of fractional binaries
        let mut deltas: Vec<f64> = Vec::new();
        for &(j, g, _) in &t.bins {
            let v = x[j];
            if v > 1e-6 && v < 1.0 - 1e-6 {
                let d = g.abs();
                if !deltas.iter().any(|&e| (e - d).abs() <= 1e-9 * d) {
                    deltas.push(d);
                }
            }
        }
        if deltas.is_empty() {
            return None;
        }
        deltas.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        deltas.truncate(8);
        let mut best: Option<(f64, f64)> = None; // (efficacy, delta)
        for &d in &deltas {
            if let Some(e) = t.efficacy(d, x) {
                if best.is_none_or(|b| e > b.0) {
                    best = Some((e, d));
                }
            }
        }
        let (mut eff, mut delta) = best?;
        let d0 = delta;
        for k in [2.0, 4.0, 8.0] {
            if let Some(e) = t.efficacy(d0 / k, x) {
                if e > eff + 1e-12 {
                    eff = e;
                    delta = d0 / k;
                }
            }
        }
        // flip complementations of fractional binaries, closest to 1/2 first
        let mut order: Vec<usize> = (0..t.bins.len())
            .filter(|&i| {
                let v = x[t.bins[i].0];
                v > 1e-6 && v < 1.0 - 1e-6
            })
            .collect();
        order.sort_by(|&a, &b| {
            let da = (x[t.bins[a].0] - 0.5).abs();
            let db = (x[t.bins[b].0] - 0.5).abs();
            da.partial_cmp(&db).unwrap_or(std::cmp::Ordering::Equal)
        });
        for &i in order.iter().take(MAX_FLIPS) {
            t.bins[i].2 = !t.bins[i].2;
            match t.efficacy(delta, x) {
                Some(e) if e > eff + 1e-12 => eff = e,
                _ => t.bins[i].2 = !t.bins[i].2,
            }
        }
        if eff < min_efficacy {
            return None;
        }
        self.back_substitute(&t, delta, x, min_efficacy)
    }

    /// The MIR of `t` with `delta`, in the original variables, checked at `x`.
    fn back_substitute(&self, t: &Transformed, delta: f64, x: &[f64], min_eff: f64) -> Option<Cut> {
        let bt = t.beta_c() / delta;
        let f0 = bt - bt.floor();
        let mut rhs = bt.floor();
        let mut coef = vec![0.0; 0];
        coef.resize(self.n, 0.0);
        let mut vars: Vec<usize> = Vec::new();
        let mut add = |j: usize, v: f64, coef: &mut Vec<f64>| {
            if coef[j] == 0.0 && !vars.contains(&j) {
                vars.push(j);
            }
            coef[j] += v;
        };
        for &(j, g, comp) in &t.bins {
            let gz = if comp { -g } else { g } / delta;
            let fz = gz - gz.floor();
            let pi = gz.floor() + (fz - f0).max(0.0) / (1.0 - f0);
            if comp {
                // pi (1 - y)
                rhs -= pi;
                add(j, -pi, &mut coef);
            } else {
                add(j, pi, &mut coef);
            }
        }
        for &(j, c, sub, _) in &t.cont {
            if c >= 0.0 {
                continue;
            }
            let rho = c / (delta * (1.0 - f0));
            match sub {
                Sub::Lb(l) => {
                    add(j, rho, &mut coef);
                    rhs += rho * l;
                }
                Sub::Ub(u) => {
                    add(j, -rho, &mut coef);
                    rhs -= rho * u;
                }
                Sub::Vlb(vb) => {
                    add(j, rho, &mut coef);
                    add(vb.bin, -rho * vb.coef, &mut coef);
                    rhs += rho * vb.d;
                }
                Sub::Vub(vb) => {
                    add(j, -rho, &mut coef);
                    add(vb.bin, rho * vb.coef, &mut coef);
                    rhs -= rho * vb.d;
                }
            }
        }
        let coeffs: Vec<(usize, f64)> = vars.iter().map(|&j| (j, coef[j])).collect();
        let (coeffs, rhs) = tidy(coeffs, rhs, &self.lb, &self.ub, x)?;
        Cut::at(coeffs, rhs, x, min_eff)
    }
}

/// A cut `coeffs <= rhs` made safe to add: coefficients below `TINY_COEF` times the largest
/// relaxed away by their bounds (`None` when such a bound is infinite or a number is not
/// finite), sorted by variable, and the right-hand side raised by `1e-10 (1 + sum |a_j x_j| +
/// |rhs|)` for the rounding of the sums that made it.
pub(super) fn tidy(
    coeffs: Vec<(usize, f64)>,
    mut rhs: f64,
    lb: &[f64],
    ub: &[f64],
    x: &[f64],
) -> Option<(Vec<(usize, f64)>, f64)> {
    let big = coeffs.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    if !(big > 0.0 && big.is_finite() && rhs.is_finite()) {
        return None;
    }
    let mut out = Vec::with_capacity(coeffs.len());
    for (j, v) in coeffs {
        if v.abs() <= TINY_COEF * big {
            let b = if v > 0.0 { lb[j] } else { ub[j] };
            if v != 0.0 {
                if !b.is_finite() {
                    return None;
                }
                rhs -= v * b;
            }
        } else {
            out.push((j, v));
        }
    }
    out.sort_by_key(|e| e.0);
    let mag: f64 = out.iter().map(|&(j, v)| (v * x[j]).abs()).sum::<f64>() + rhs.abs();
    rhs += 1e-10 * (1.0 + mag);
    rhs.is_finite().then_some((out, rhs))
}

/// A row after bound substitution: binaries `(var, g, complemented)`, continuous
/// `(var, c, substitution, x' at the point)`, right-hand side before complementing.
#[derive(Debug, Default)]
struct Transformed {
    bins: Vec<(usize, f64, bool)>,
    cont: Vec<(usize, f64, Sub, f64)>,
    beta: f64,
}

impl Transformed {
    fn add_bin(&mut self, j: usize, g: f64) {
        match self.bins.iter_mut().find(|b| b.0 == j) {
            Some(b) => b.1 += g,
            None => self.bins.push((j, g, false)),
        }
    }

    /// The right-hand side after complementing (`y = 1 - z` moves `g` to the right).
    fn beta_c(&self) -> f64 {
        self.beta - self.bins.iter().filter(|b| b.2).map(|b| b.1).sum::<f64>()
    }

    /// Efficacy at `x` of the MIR with `delta` in the transformed space (`None`: `f0` out of
    /// range).
    fn efficacy(&self, delta: f64, x: &[f64]) -> Option<f64> {
        let bt = self.beta_c() / delta;
        if bt.is_nan() || bt.abs() > MAX_SCALED_RHS {
            return None;
        }
        let f0 = bt - bt.floor();
        if !(MIN_FRAC..=MAX_FRAC).contains(&f0) {
            return None;
        }
        let mut lhs = 0.0;
        let mut norm2 = 0.0;
        for &(j, g, comp) in &self.bins {
            let (gz, z) = if comp {
                (-g / delta, 1.0 - x[j])
            } else {
                (g / delta, x[j])
            };
            let fz = gz - gz.floor();
            let pi = gz.floor() + (fz - f0).max(0.0) / (1.0 - f0);
            lhs += pi * z;
            norm2 += pi * pi;
        }
        for &(_, c, _, xp) in &self.cont {
            if c < 0.0 {
                let rho = c / (delta * (1.0 - f0));
                lhs += rho * xp;
                norm2 += rho * rho;
            }
        }
        (norm2 > 0.0).then(|| (lhs - bt.floor()) / norm2.sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One period of lot sizing, `s0 + x - s1 = 3`, `x <= 10 y`, at the relaxation's point
    /// `x = 3, y = 0.3`: the rounding of the balance row with the variable bound gives the
    /// (l, S) inequality `x <= 3 y + s1` (here `x - 3 y - s1 <= 0`, violated by 2.1).
    #[test]
    fn lot_sizing_period_gives_the_l_s_inequality() {
        let mut p = Miqp::new("lot");
        let s0 = p.add_var("s0", 0.0, f64::INFINITY);
        let x = p.add_var("x", 0.0, f64::INFINITY);
        let s1 = p.add_var("s1", 0.0, f64::INFINITY);
        let y = p.add_binary("y");
        p.add_row("bal", vec![(s0, 1.0), (x, 1.0), (s1, -1.0)], 3.0, 3.0);
        p.add_row("vub", vec![(x, 1.0), (y, -10.0)], f64::NEG_INFINITY, 0.0);
        let pt = [0.0, 3.0, 0.0, 0.3];
        let lim = SepLimits {
            max_aggregations: 5,
            max_fails: 100,
            min_efficacy: 1e-4,
        };
        let cuts = Separator::new(&p).separate(&pt, lim);
        // scaled so that x has coefficient 1
        let found = cuts.iter().any(|c| {
            let get = |j: usize| c.coeffs.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
            let a = get(x);
            a > 0.0
                && (get(y) / a + 3.0).abs() < 1e-9
                && (get(s1) / a + 1.0).abs() < 1e-9
                && get(s0).abs() < 1e-12
                && (c.rhs / a).abs() < 1e-8
        });
        assert!(found, "{cuts:?}");
        for c in &cuts {
            let act = |v: &[f64]| c.coeffs.iter().map(|&(j, a)| a * v[j]).sum::<f64>();
            assert!(act(&pt) > c.rhs, "not violated: {c:?}");
            // feasible points of the mixed-binary set: produce all now, or carry it in
            for v in [
                [0.0, 3.0, 0.0, 1.0],
                [3.0, 0.0, 0.0, 0.0],
                [0.0, 10.0, 7.0, 1.0],
            ] {
                assert!(act(&v) <= c.rhs + 1e-9, "{c:?} cuts off {v:?}");
            }
        }
    }
}
