//! The random MIQP generator: continuous variables and binaries linked by big-M rows,
//! cardinality and pairwise logic rows, random rows around a random point; options add
//! integer infeasibility, what presolve looks for, and names and bounds that LP files must
//! carry.

use super::{randn, INF};
use nalgebra::DMatrix;
use rand::rngs::SmallRng;
use rand::Rng;
use runtime::miqp::Miqp;

/// What a random MIQP contains beyond the base (see [`random_miqp`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Integer infeasibility with a feasible relaxation (a chain `d_a = d_b`, `sum = 1`, half
    /// the time) and random rows that cut off their random point (otherwise they hold there).
    pub tight: bool,
    /// What presolve looks for: big-M rows active at `d = 0`, sparse random rows, a fixed
    /// variable, a binary fixed by its bounds, isolated binaries and variables, singleton rows,
    /// repeated indices, a scaled duplicate row, cost-neutral indicators, an equality. These
    /// add binaries beyond `nb`.
    pub presolve_targets: bool,
    /// Names that LP files must sanitize (`x[0]`, `delta(0)`, `bigM 0`) and one-sided bounds
    /// on the continuous variables.
    pub lp_names: bool,
}

/// A random MIQP with `nc` continuous variables and `nb` binaries (more with
/// `presolve_targets`): a positive definite objective on the continuous part, binaries costed
/// or not (half each), one big-M row per binary, a cardinality row (70 %), `nb / 3` logic rows
/// `d_a + d_b <= 1` or `d_a >= d_b`, and up to three random rows around a random point.
pub fn random_miqp(rng: &mut SmallRng, nc: usize, nb: usize, o: Options) -> Miqp {
    let mut p = Miqp::new("random");
    let mut cont = Vec::new();
    for i in 0..nc {
        let (l, u) = if o.lp_names {
            match rng.random_range(0..4) {
                0 => (-INF, INF),
                1 => (-3.0, INF),
                2 => (-INF, 4.0),
                _ => (-5.5, 5.25),
            }
        } else if rng.random_bool(0.2) {
            (-INF, INF)
        } else {
            (-5.0, 5.0)
        };
        let name = if o.lp_names {
            format!("x[{i}]")
        } else {
            format!("x{i}")
        };
        cont.push(p.add_var(name, l, u));
    }
    let mut bins = Vec::new();
    for k in 0..nb {
        let name = if o.lp_names {
            format!("delta({k})")
        } else {
            format!("d{k}")
        };
        bins.push(p.add_binary(name));
    }
    let n = nc + nb;
    // objective: continuous part positive definite, binaries costed or not
    let costed: Vec<bool> = (0..nb).map(|_| rng.random_bool(0.5)).collect();
    let G = DMatrix::from_fn(n, n, |_, _| randn(rng));
    let mut Q = &G * G.transpose() * 0.5;
    for k in 0..nb {
        if !costed[k] {
            let j = nc + k;
            for i in 0..n {
                Q[(i, j)] = 0.0;
                Q[(j, i)] = 0.0;
            }
        }
    }
    for i in 0..nc {
        Q[(i, i)] += 0.1;
    }
    let all: Vec<usize> = (0..n).collect();
    p.add_quadratic_block(&all, &Q);
    for j in 0..n {
        p.q[j] = 2.0 * randn(rng);
    }
    p.c = randn(rng);
    // big-M rows: x_i <= off + M (1 - d_k), x_i >= off - M d_k, (targets) x_i <= off + M d_k
    let M = 20.0;
    let bigm = |k: usize, kind: &str| {
        if o.lp_names {
            format!("bigM {kind} {k}")
        } else {
            format!("bigm_{kind}{k}")
        }
    };
    if nc > 0 {
        for k in 0..nb {
            let i = cont[rng.random_range(0..nc)];
            let off = 3.0 * randn(rng);
            if o.presolve_targets && rng.random_bool(0.3) {
                // active when d = 0 (x <= off + M d): d locked downward only
                p.add_row(bigm(k, "rev"), vec![(i, 1.0), (bins[k], -M)], -INF, off);
            } else if rng.random_bool(0.5) {
                p.add_row(bigm(k, "up"), vec![(i, 1.0), (bins[k], M)], -INF, off + M);
            } else {
                p.add_row(bigm(k, "lo"), vec![(i, 1.0), (bins[k], -M)], off - M, INF);
            }
        }
    }
    // cardinality rows
    if nb > 1 && rng.random_bool(0.7) {
        let lo = rng.random_range(0..=nb / 2) as f64;
        let hi = lo + rng.random_range(0..=nb / 2) as f64;
        p.add_row("card", bins.iter().map(|&j| (j, 1.0)).collect(), lo, hi);
    }
    // pairwise logic rows d_a + d_b <= 1 or d_a >= d_b
    for r in 0..nb / 3 {
        let a = bins[rng.random_range(0..nb)];
        let b = bins[rng.random_range(0..nb)];
        if a != b {
            if rng.random_bool(0.5) {
                p.add_row(format!("excl{r}"), vec![(a, 1.0), (b, 1.0)], -INF, 1.0);
            } else {
                p.add_row(format!("impl{r}"), vec![(a, 1.0), (b, -1.0)], 0.0, INF);
            }
        }
    }
    // integer infeasibility with a feasible relaxation: d_a = d_b on a chain, sum = 1
    if o.tight && nb >= 2 && rng.random_bool(0.5) {
        let len = rng.random_range(2..=nb.min(4));
        let start = rng.random_range(0..=nb - len);
        for t in 0..len - 1 {
            let (a, b) = (bins[start + t], bins[start + t + 1]);
            p.add_row(format!("chain{t}"), vec![(a, 1.0), (b, -1.0)], 0.0, 0.0);
        }
        let sum: Vec<(usize, f64)> = (0..len).map(|t| (bins[start + t], 1.0)).collect();
        p.add_row("chain_sum", sum, 1.0, 1.0);
    }
    // random rows around a random point (dense; sparse with the presolve targets)
    let nr = rng.random_range(0..=3);
    let x0: Vec<f64> = (0..n)
        .map(|j| {
            if j >= nc {
                rng.random_range(0..2) as f64
            } else {
                2.0 * randn(rng)
            }
        })
        .collect();
    for r in 0..nr {
        let a: Vec<(usize, f64)> = if o.presolve_targets {
            let mut a = Vec::new();
            for j in 0..n {
                if rng.random_bool(0.6) {
                    a.push((j, randn(rng)));
                }
            }
            if a.is_empty() {
                continue;
            }
            a
        } else {
            (0..n).map(|j| (j, randn(rng))).collect()
        };
        let ax: f64 = a.iter().map(|&(j, v)| v * x0[j]).sum();
        let w = if o.tight {
            -0.5 - rng.random::<f64>() * 3.0
        } else {
            rng.random::<f64>() * 2.0
        };
        p.add_row(format!("dense{r}"), a, -INF, ax + w);
    }
    if o.presolve_targets {
        add_presolve_targets(rng, &mut p, &cont, &bins, M);
    }
    p
}

/// Fixed variables, isolated ones, singleton rows, repeated indices, a duplicate row,
/// indicators and an equality (see [`Options::presolve_targets`]).
fn add_presolve_targets(rng: &mut SmallRng, p: &mut Miqp, cont: &[usize], bins: &[usize], M: f64) {
    let (nc, nb) = (cont.len(), bins.len());
    // a continuous variable fixed by its bounds, coupled by P and rows
    if rng.random_bool(0.5) {
        let v = randn(rng);
        let f = p.add_var("fixed", v, v);
        if nc > 0 {
            let i = cont[rng.random_range(0..nc)];
            p.add_quadratic(f, i, 0.2 * rng.random::<f64>());
            if nb > 0 {
                let k = bins[rng.random_range(0..nb)];
                p.add_row("with_fixed", vec![(i, 1.0), (f, 1.0), (k, -M)], -INF, 2.0);
            }
        }
        p.add_quadratic(f, f, 1.0);
        p.q[f] = randn(rng);
    }
    // a binary fixed by its bounds
    if nb > 2 && rng.random_bool(0.3) {
        let k = bins[rng.random_range(0..nb)];
        if rng.random_bool(0.5) {
            p.vars[k].lb = 1.0;
        } else {
            p.vars[k].ub = 0.0;
        }
    }
    // isolated binaries and continuous variables
    for t in 0..rng.random_range(0..=2) {
        let b = p.add_binary(format!("iso_b{t}"));
        p.q[b] = randn(rng);
        if rng.random_bool(0.5) {
            p.add_quadratic(b, b, rng.random::<f64>() * 2.0);
        }
    }
    for t in 0..rng.random_range(0..=2) {
        let (l, u) = match rng.random_range(0..3) {
            0 => (-INF, INF),
            1 => (-1.0, 1.0),
            _ => (0.0, INF),
        };
        let y = p.add_var(format!("iso_x{t}"), l, u);
        p.q[y] = 2.0 * randn(rng);
        p.add_quadratic(y, y, 0.1 + rng.random::<f64>());
    }
    // singleton rows
    if nc > 0 {
        for t in 0..rng.random_range(0..=2) {
            let i = cont[rng.random_range(0..nc)];
            let a = randn(rng);
            let b = 3.0 * randn(rng);
            let (lo, hi) = if rng.random_bool(0.5) {
                (-INF, b)
            } else {
                (b - 4.0, b)
            };
            p.add_row(format!("single{t}"), vec![(i, a)], lo, hi);
        }
    }
    // repeated indices: split the first coefficient of a row
    if p.m() > 0 && rng.random_bool(0.5) {
        let r = rng.random_range(0..p.m());
        if let Some(&(j, v)) = p.rows[r].coeffs.first() {
            p.rows[r].coeffs[0].1 = 0.25 * v;
            p.rows[r].coeffs.push((j, 0.75 * v));
        }
    }
    // a scaled duplicate of a row
    if p.m() > 0 && rng.random_bool(0.5) {
        let r = rng.random_range(0..p.m());
        let t = if rng.random_bool(0.5) { 2.0 } else { -0.5 };
        let row = p.rows[r].clone();
        let coeffs = row.coeffs.iter().map(|&(j, v)| (j, t * v)).collect();
        let shift = rng.random::<f64>();
        let (lo, hi) = if t > 0.0 {
            (t * row.lo + shift, t * row.hi - shift)
        } else {
            (t * row.hi, t * row.lo)
        };
        p.add_row("dup", coeffs, lo, hi);
    }
    // indicators d <=> [a'x <= 0] on bounded continuous variables, cost neutral (no cost, or
    // the regularization 0.1 d^2 - 0.1 d), sometimes used by a logic row, sometimes with a gap
    let bounded: Vec<usize> = cont
        .iter()
        .copied()
        .filter(|&i| p.vars[i].lb.is_finite() && p.vars[i].ub.is_finite())
        .collect();
    if !bounded.is_empty() {
        for t in 0..rng.random_range(0..=2) {
            let mut a: Vec<(usize, f64)> = Vec::new();
            for &i in &bounded {
                if a.is_empty() || rng.random_bool(0.5) {
                    a.push((i, randn(rng)));
                }
            }
            let M: f64 = a
                .iter()
                .map(|&(i, v)| v.abs() * p.vars[i].ub.abs().max(p.vars[i].lb.abs()))
                .sum::<f64>()
                + rng.random::<f64>();
            let d = p.add_binary(format!("ind{t}"));
            if rng.random_bool(0.5) {
                p.add_quadratic(d, d, 0.2);
                p.q[d] = -0.1;
            }
            // eps > 0: an either-or constraint (y <= 0 or y >= eps), not removable
            let eps = match rng.random_range(0..10) {
                0 => 1e-3,
                1 | 2 => 0.5 + rng.random::<f64>(),
                _ => 0.0,
            };
            let mut up = a.clone();
            up.push((d, M));
            p.add_row(format!("ind_up{t}"), up, -INF, M);
            let mut lo = a.clone();
            lo.push((d, M + eps));
            p.add_row(format!("ind_lo{t}"), lo, eps, INF);
            if nb > 0 && rng.random_bool(0.3) {
                let k = bins[rng.random_range(0..nb)];
                p.add_row(format!("ind_use{t}"), vec![(d, 1.0), (k, 1.0)], -INF, 1.0);
            }
        }
    }
    // an equality: y = 3 d, y costed
    if nb > 0 && rng.random_bool(0.4) {
        let k = bins[rng.random_range(0..nb)];
        let y = p.add_var("eq_y", -10.0, 10.0);
        p.add_row("eq", vec![(y, 1.0), (k, -3.0)], 0.0, 0.0);
        p.add_quadratic(y, y, 0.5);
        p.q[y] = randn(rng);
        if nc > 0 {
            let i = cont[rng.random_range(0..nc)];
            p.add_row(
                "eq_two",
                vec![(i, 1.0), (y, 1.0)],
                -6.0 - 4.0 * rng.random::<f64>(),
                6.0,
            );
        }
    }
}
