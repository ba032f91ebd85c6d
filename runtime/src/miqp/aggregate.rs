//! Aggregation: continuous variables defined by equality rows are substituted out, before the
//! rest of presolve.
//!
//! For an equality row `a_j x_j + sum_k a_k x_k = b` with `x_j` continuous, `x_j = (b - sum_k
//! a_k x_k) / a_j` replaces `x_j` in every other row and in the objective (`P` gets the fill
//! `P_jj g g'` and the cross terms, `q` and `c` the constants). The row itself stays as the
//! bound row `lb_j <= x_j(...) <= ub_j` over the other variables, unless those bounds are
//! implied by the row over the other variables' bounds (an implied-free variable: the row is
//! dropped). Postsolve evaluates the definitions in reverse order of elimination.
//!
//! In the sparse form of an MPC problem (states as variables, dynamics as equality rows) this
//! eliminates the states whose bounds matter least and gives back the condensed form's rows
//! over the inputs, whose explicit bounds make bound propagation strong again.
//!
//! Which variable of a row: the continuous one whose explicit range the row's implied range
//! fills least (a free variable first), among those with `|a_j|` at least `pivot_ratio` times
//! the row's largest coefficient (for stability); a row is skipped when its fill (other rows
//! of `x_j` times the row's length) exceeds `max_fill`, and aggregation stops when the rows'
//! nonzeros would exceed `max_growth` times the original ones.

use super::presolve::finite_max;
use super::{Miqp, Row};
use std::collections::BTreeMap;

/// Settings of the aggregation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AggregateSettings {
    /// Smallest `|a_j| / max_k |a_k|` of the eliminated variable in its row (0.01).
    pub pivot_ratio: f64,
    /// Largest fill of one elimination: (other rows of the variable) x (row length - 1) (5000).
    pub max_fill: usize,
    /// Row nonzeros at most this many times the original ones (plus 1000) (4).
    pub max_growth: f64,
}

impl Default for AggregateSettings {
    fn default() -> Self {
        AggregateSettings {
            pivot_ratio: 0.01,
            max_fill: 5000,
            max_growth: 4.0,
        }
    }
}

/// `x_var = c0 + sum_k g_k x_k` (original indices).
#[derive(Debug, Clone, PartialEq)]
pub struct Definition {
    /// The eliminated variable.
    pub var: usize,
    /// Constant.
    pub c0: f64,
    /// Coefficients over variables not eliminated before this one.
    pub terms: Vec<(usize, f64)>,
}

/// The problem with aggregated variables substituted out (they keep their index: no row, no
/// cost, bounds `[0, 0]`) and their definitions, in elimination order.
#[derive(Debug, Clone)]
pub struct Aggregated {
    /// The substituted problem (same variables, rows in the original order, dropped rows
    /// removed).
    pub problem: Miqp,
    /// The definitions, in elimination order.
    pub defs: Vec<Definition>,
    /// Rows dropped (implied-free eliminations).
    pub dropped_rows: usize,
    /// Row `k` of `problem` is original row `row_map[k]`.
    pub row_map: Vec<usize>,
}

impl Aggregated {
    /// Overwrite the aggregated variables of `x` (a point of the original problem's size) by
    /// their definitions.
    pub fn postsolve(&self, x: &mut [f64]) {
        for d in self.defs.iter().rev() {
            x[d.var] = d.c0 + d.terms.iter().map(|&(k, g)| g * x[k]).sum::<f64>();
        }
    }
}

/// Aggregate `p` (validated). `None` when no variable was eliminated.
pub fn aggregate(p: &Miqp, s: &AggregateSettings) -> Option<Aggregated> {
    let n = p.n();
    let (lb, ub) = p.var_bounds();
    let binary: Vec<bool> = p.vars.iter().map(|v| v.binary).collect();
    let mut rows = Rows::new(p);
    let limit = (s.max_growth * rows.nnz as f64) as usize + 1000;
    let mut obj = (p.quad.clone(), p.q.clone(), p.c);
    let mut gone = vec![false; n];
    let mut defs = Vec::new();
    let mut dropped = 0;
    for r in 0..rows.map.len() {
        let (lo, hi) = (rows.lo[r], rows.hi[r]);
        if !rows.alive[r] || lo != hi || !lo.is_finite() || rows.map[r].len() < 2 {
            continue;
        }
        let Some((j, implied)) = pick(&rows.map[r], lo, &lb, &ub, &binary, s) else {
            continue;
        };
        let others = rows.others(r, j);
        let fill = others.len() * (rows.map[r].len() - 1);
        if fill > s.max_fill || rows.nnz + fill > limit || rows.overflows(r, j, &others, &obj.0) {
            continue;
        }
        let aj = rows.map[r][&j];
        let c0 = lo / aj;
        let terms: Vec<(usize, f64)> = rows.map[r]
            .iter()
            .filter(|(&k, _)| k != j)
            .map(|(&k, &a)| (k, -a / aj))
            .collect();
        rows.substitute(j, c0, &terms, &others);
        substitute_objective(&mut obj.0, &mut obj.1, &mut obj.2, j, c0, &terms);
        let bounds = (!implied).then_some((lb[j], ub[j]));
        dropped += usize::from(rows.retire(r, j, bounds));
        gone[j] = true;
        defs.push(Definition { var: j, c0, terms });
    }
    if defs.is_empty() {
        return None;
    }
    let (mut quad, mut q, c) = obj;
    let mut out = p.clone();
    for (j, v) in out.vars.iter_mut().enumerate() {
        if gone[j] {
            v.lb = 0.0;
            v.ub = 0.0;
            q[j] = 0.0;
        }
    }
    out.rows = p
        .rows
        .iter()
        .enumerate()
        .filter(|(r, _)| rows.alive[*r])
        .map(|(r, row)| Row {
            name: row.name.clone(),
            coeffs: rows.map[r].iter().map(|(&k, &a)| (k, a)).collect(),
            lo: rows.lo[r],
            hi: rows.hi[r],
        })
        .collect();
    quad.retain(|&(i, k), v| *v != 0.0 && !gone[i] && !gone[k]);
    out.quad = quad;
    out.q = q;
    out.c = c;
    Some(Aggregated {
        problem: out,
        defs,
        dropped_rows: dropped,
        row_map: (0..p.m()).filter(|&r| rows.alive[r]).collect(),
    })
}

/// The rows during aggregation: sorted coefficient maps, bounds, which are left, the rows of
/// each variable (may hold rows it has left) and the nonzeros.
struct Rows {
    map: Vec<BTreeMap<usize, f64>>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    alive: Vec<bool>,
    cols: Vec<Vec<usize>>,
    nnz: usize,
}

impl Rows {
    fn new(p: &Miqp) -> Rows {
        let map: Vec<BTreeMap<usize, f64>> = p
            .rows
            .iter()
            .map(|r| {
                let mut m = BTreeMap::new();
                for &(j, a) in &r.coeffs {
                    *m.entry(j).or_insert(0.0) += a;
                }
                m.retain(|_, a| *a != 0.0);
                m
            })
            .collect();
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); p.n()];
        for (r, row) in map.iter().enumerate() {
            for &j in row.keys() {
                cols[j].push(r);
            }
        }
        Rows {
            nnz: map.iter().map(|r| r.len()).sum(),
            alive: vec![true; map.len()],
            lo: p.rows.iter().map(|r| r.lo).collect(),
            hi: p.rows.iter().map(|r| r.hi).collect(),
            map,
            cols,
        }
    }

    /// The rows left, other than `r`, that may hold `x_j`.
    fn others(&self, r: usize, j: usize) -> Vec<usize> {
        self.cols[j]
            .iter()
            .copied()
            .filter(|&t| t != r && self.alive[t])
            .collect()
    }

    /// Whether eliminating `x_j` by row `r` would create magnitudes near overflow (past 1e150)
    /// in the other rows or the objective (`quad`: `P`'s upper triangle).
    fn overflows(
        &self,
        r: usize,
        j: usize,
        others: &[usize],
        quad: &BTreeMap<(usize, usize), f64>,
    ) -> bool {
        let aj = self.map[r][&j];
        let amax = self.map[r].values().fold(0.0f64, |m, a| m.max(a.abs()));
        let smax = others
            .iter()
            .filter_map(|&t| self.map[t].get(&j))
            .fold(0.0f64, |m, a| m.max(a.abs()));
        let pj = quad
            .iter()
            .filter(|(&(a, c), _)| a == j || c == j)
            .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
        let g = amax / aj.abs();
        let big = |v: f64| !(v.is_finite() && v < 1e150);
        big(g * smax) || big(pj * g * g) || big((self.lo[r] / aj).abs() * (smax + pj * g + 1.0))
    }

    /// In each row of `others`: `a_sj x_j` becomes `a_sj (c0 + sum g_k x_k)`.
    fn substitute(&mut self, j: usize, c0: f64, terms: &[(usize, f64)], others: &[usize]) {
        for &t in others {
            let Some(asj) = self.map[t].remove(&j) else {
                continue;
            };
            self.nnz -= 1;
            for &(k, g) in terms {
                let e = self.map[t].entry(k).or_insert_with(|| {
                    self.nnz += 1;
                    self.cols[k].push(t);
                    0.0
                });
                *e += asj * g;
            }
            self.map[t].retain(|_, a| *a != 0.0);
            self.lo[t] -= asj * c0;
            self.hi[t] -= asj * c0;
        }
        self.cols[j].clear();
    }

    /// Row `r` (`a_j x_j + rest = b`) without `x_j`: dropped when `bounds` is `None` (implied;
    /// returns true), else `b - a_j x_j` over `x_j`'s bounds, the bound row of `x_j`.
    fn retire(&mut self, r: usize, j: usize, bounds: Option<(f64, f64)>) -> bool {
        let b = self.lo[r];
        let aj = self.map[r].remove(&j).unwrap_or(0.0);
        self.nnz -= 1;
        match bounds {
            None => {
                self.alive[r] = false;
                self.nnz -= self.map[r].len();
                true
            }
            Some((lb, ub)) => {
                let (a, z) = (b - aj * ub, b - aj * lb);
                self.lo[r] = a.min(z);
                self.hi[r] = a.max(z);
                false
            }
        }
    }
}

/// The variable of the equality row `row = b` to eliminate, and whether its bounds are implied
/// by the row over the other variables' bounds.
fn pick(
    row: &BTreeMap<usize, f64>,
    b: f64,
    lb: &[f64],
    ub: &[f64],
    binary: &[bool],
    s: &AggregateSettings,
) -> Option<(usize, bool)> {
    let amax = row.values().fold(0.0f64, |m, a| m.max(a.abs()));
    // activity range of the whole row, counting infinite contributions
    let (mut lo, mut hi, mut nlo, mut nhi) = (0.0, 0.0, 0usize, 0usize);
    let term = |j: usize, a: f64| {
        if a > 0.0 {
            (a * lb[j], a * ub[j])
        } else {
            (a * ub[j], a * lb[j])
        }
    };
    for (&j, &a) in row {
        let (l, h) = term(j, a);
        if l.is_finite() {
            lo += l;
        } else {
            nlo += 1;
        }
        if h.is_finite() {
            hi += h;
        } else {
            nhi += 1;
        }
    }
    let mut best: Option<(f64, usize, bool)> = None;
    for (&j, &a) in row {
        if binary[j] || a.abs() < s.pivot_ratio * amax {
            continue;
        }
        let (l, h) = term(j, a);
        // range of sum_{k != j} a_k x_k
        let olo = if l.is_finite() {
            (nlo == 0).then_some(lo - l)
        } else {
            (nlo == 1).then_some(lo)
        };
        let ohi = if h.is_finite() {
            (nhi == 0).then_some(hi - h)
        } else {
            (nhi == 1).then_some(hi)
        };
        // x_j = (b - others) / a
        let (xlo, xhi) = match (olo, ohi) {
            (Some(ol), Some(oh)) => {
                let (u, v) = ((b - oh) / a, (b - ol) / a);
                (u.min(v), u.max(v))
            }
            (Some(ol), None) => {
                if a > 0.0 {
                    (f64::NEG_INFINITY, (b - ol) / a)
                } else {
                    ((b - ol) / a, f64::INFINITY)
                }
            }
            (None, Some(oh)) => {
                if a > 0.0 {
                    ((b - oh) / a, f64::INFINITY)
                } else {
                    (f64::NEG_INFINITY, (b - oh) / a)
                }
            }
            (None, None) => (f64::NEG_INFINITY, f64::INFINITY),
        };
        // relative to the finite bounds only: an infinite one made this 1e3 (`x >= 0` taken
        // as implied by `x >= -59`)
        let tol = 1e-9 * (1.0 + finite_max(lb[j], ub[j]).min(1e12));
        let implied = xlo >= lb[j] - tol && xhi <= ub[j] + tol;
        let width = ub[j] - lb[j];
        // how much of the explicit range the implied one fills: small = the bound matters less
        let score = if !width.is_finite() {
            0.0
        } else if width <= 0.0 {
            f64::INFINITY
        } else {
            let iw = (xhi.min(ub[j]) - xlo.max(lb[j])).max(0.0);
            if implied {
                0.0
            } else {
                1.0 + (xhi - xlo) / width - iw / width
            }
        };
        if !score.is_finite() {
            continue;
        }
        if best.is_none_or(|(bs, _, _)| score < bs) {
            best = Some((
                score,
                j,
                implied || (lb[j] == f64::NEG_INFINITY && ub[j] == f64::INFINITY),
            ));
        }
    }
    best.map(|(_, j, imp)| (j, imp))
}

/// `1/2 x'Px + q'x + c` with `x_j = c0 + sum g_k x_k` substituted (`P` as its upper triangle).
fn substitute_objective(
    quad: &mut BTreeMap<(usize, usize), f64>,
    q: &mut [f64],
    c: &mut f64,
    j: usize,
    c0: f64,
    g: &[(usize, f64)],
) {
    let key = |a: usize, b: usize| if a <= b { (a, b) } else { (b, a) };
    let add = |quad: &mut BTreeMap<(usize, usize), f64>, a: usize, b: usize, v: f64| {
        if v != 0.0 {
            *quad.entry(key(a, b)).or_insert(0.0) += v;
        }
    };
    // P entries touching j
    let touching: Vec<((usize, usize), f64)> = quad
        .range((0, 0)..)
        .filter(|(&(a, b), _)| a == j || b == j)
        .map(|(&k, &v)| (k, v))
        .collect();
    for (k, _) in &touching {
        quad.remove(k);
    }
    // q_j x_j
    let qj = q[j];
    q[j] = 0.0;
    *c += qj * c0;
    for &(k, gk) in g {
        q[k] += qj * gk;
    }
    for ((a, b), v) in touching {
        if a == b {
            // 1/2 P_jj (c0 + g'x)^2
            *c += 0.5 * v * c0 * c0;
            for (t, &(k, gk)) in g.iter().enumerate() {
                q[k] += v * c0 * gk;
                add(quad, k, k, v * gk * gk);
                for &(l, gl) in &g[t + 1..] {
                    add(quad, k, l, v * gk * gl);
                }
            }
        } else {
            // P_jk x_j x_k = P_jk (c0 + g'x) x_k
            let k = if a == j { b } else { a };
            q[k] += v * c0;
            for &(i, gi) in g {
                if i == k {
                    add(quad, k, k, 2.0 * v * gi);
                } else {
                    add(quad, i, k, v * gi);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::miqp::Variable;

    fn var(name: &str, lb: f64, ub: f64, binary: bool) -> Variable {
        Variable {
            name: name.into(),
            lb,
            ub,
            binary,
        }
    }

    /// x1 = 0.5 x0 + u0, x2 = 0.5 x1 + u1, cost x1^2 + x2^2 + u0 x2, row x2 + d <= 3.
    fn chain() -> Miqp {
        let mut quad = BTreeMap::new();
        quad.insert((1, 1), 2.0);
        quad.insert((2, 2), 2.0);
        quad.insert((2, 3), 1.0);
        Miqp {
            name: "chain".into(),
            vars: vec![
                var("x1", -100.0, 100.0, false),
                var("x2", -1.0, 1.0, false),
                var("u0", -1.0, 1.0, false),
                var("u1", -1.0, 1.0, false),
                var("d", 0.0, 1.0, true),
            ],
            rows: vec![
                Row {
                    name: "dyn1".into(),
                    coeffs: vec![(0, 1.0), (2, -1.0)],
                    lo: 0.25,
                    hi: 0.25,
                },
                Row {
                    name: "dyn2".into(),
                    coeffs: vec![(1, 1.0), (0, -0.5), (3, -1.0)],
                    lo: 0.0,
                    hi: 0.0,
                },
                Row {
                    name: "bigm".into(),
                    coeffs: vec![(1, 1.0), (4, 3.0)],
                    lo: f64::NEG_INFINITY,
                    hi: 3.0,
                },
            ],
            q: vec![1.0, 0.0, 0.5, 0.0, -1.0],
            quad,
            c: 2.0,
        }
    }

    #[test]
    fn substitution_keeps_objective_and_rows() {
        let p = chain();
        let ag = aggregate(&p, &AggregateSettings::default()).expect("aggregates");
        // x1 is implied free (0.25 + u0 within [-100, 100]); x2 is not (its [-1, 1] binds)
        assert_eq!(
            ag.defs.iter().map(|d| d.var).collect::<Vec<_>>(),
            vec![0, 1]
        );
        assert_eq!(ag.dropped_rows, 1);
        assert_eq!(ag.problem.rows.len(), 2);
        let r = &ag.problem;
        for &(u0, u1, d) in &[(0.3, -0.2, 0.0), (-1.0, 1.0, 1.0), (0.7, 0.1, 1.0)] {
            let mut x = vec![0.0, 0.0, u0, u1, d];
            let fr = r.objective(&x);
            ag.postsolve(&mut x);
            assert!((x[0] - (0.25 + u0)).abs() < 1e-12);
            assert!((x[1] - (0.5 * x[0] + u1)).abs() < 1e-12);
            assert!(
                (p.objective(&x) - fr).abs() < 1e-12,
                "{} vs {fr}",
                p.objective(&x)
            );
            // every row of both problems agrees
            // the big-M row over the substituted state: the same slack
            let v = |row: &Row, x: &[f64]| row.coeffs.iter().map(|&(j, a)| a * x[j]).sum::<f64>();
            let (ro, rr) = (&p.rows[2], &r.rows[1]);
            assert!((v(ro, &x) - ro.hi - (v(rr, &x) - rr.hi)).abs() < 1e-12);
            // x2's bounds as a row over u0, u1
            let b = &r.rows[0];
            let val: f64 = b.coeffs.iter().map(|&(j, a)| a * x[j]).sum();
            let inside = (-1.0..=1.0).contains(&x[1]);
            assert_eq!(inside, val >= b.lo - 1e-12 && val <= b.hi + 1e-12);
        }
        assert!(r.quad.keys().all(|&(i, j)| i >= 2 && j >= 2));
    }

    #[test]
    fn huge_fill_is_not_substituted() {
        let mut p = chain();
        // x1 = 0.25 + u0, with x1 also in a row with a 1e200 coefficient: that row's fill
        // would be of the order 1e200, past the guard, so dyn1 is left alone
        p.rows.push(Row {
            name: "huge".into(),
            coeffs: vec![(0, 1e200), (3, 1.0)],
            lo: f64::NEG_INFINITY,
            hi: 1.0,
        });
        // x1 is the pick of both of its definitions (implied free), so nothing is aggregated
        assert!(aggregate(&p, &AggregateSettings::default()).is_none());
        // without the huge row it is
        p.rows.pop();
        let ag = aggregate(&p, &AggregateSettings::default()).expect("aggregates");
        assert_eq!(ag.defs[0].var, 0);
    }

    #[test]
    fn binaries_and_weak_pivots_are_not_eliminated() {
        let mut p = chain();
        p.rows = vec![Row {
            name: "link".into(),
            coeffs: vec![(4, 1.0), (2, -1e-4)],
            lo: 0.0,
            hi: 0.0,
        }];
        assert!(aggregate(&p, &AggregateSettings::default()).is_none());
    }
}
