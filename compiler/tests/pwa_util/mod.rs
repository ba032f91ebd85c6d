//! Shared by the PWA tests: compile the models of models/ (with their parameter files), and an
//! MLD solver independent of `compiler::pwa` (depth-first over d with interval pruning at the
//! given (x, u), an LP over z at the leaves, z polished on the tight rows).
#![allow(dead_code)]
// Row and column indices read like the equations they implement.
#![allow(clippy::needless_range_loop)]

use crate::common::{compile_ok, params_for};
#[allow(unused_imports)] // each PWA test uses one of them
pub use crate::common::{model_files, models_dir};
use compiler::lp::{Lp, LpOutcome};
use compiler::mld::Mld;
use std::collections::BTreeMap;
use std::path::Path;

/// Compile a model file (parameters from models/params/STEM.toml when there is one).
pub fn compile_file(path: &Path) -> compiler::Compiled {
    let src = std::fs::read_to_string(path).unwrap();
    let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
    compile_src_with(&src, params_for(&stem))
}

/// Compile source text.
pub fn compile_src(src: &str) -> compiler::Compiled {
    compile_src_with(src, BTreeMap::new())
}

fn compile_src_with(
    src: &str,
    params: BTreeMap<String, compiler::params::ParamValue>,
) -> compiler::Compiled {
    let opts = compiler::Options {
        params,
        ..Default::default()
    };
    compile_ok(src, "test.hys", &opts)
}

/// One (d, z) the MLD admits at (x, u).
pub struct Solution {
    pub d: Vec<f64>,
    pub z: Vec<f64>,
}

/// Every (d, z) the rows of `mld` admit at (x, u): d by depth-first search (a row whose
/// least value over the box of the free d and the bounds of z exceeds its right-hand side
/// prunes), z by an LP at each leaf, then solved exactly on the rows tight there.
pub fn mld_solutions(mld: &Mld, x: &[f64], u: &[f64]) -> Vec<Solution> {
    let mut rhs = mld.E5.clone();
    mld.E1.mul_add(u, &mut rhs);
    mld.E4.mul_add(x, &mut rhs);
    let mut d = vec![f64::NAN; mld.nd];
    let mut out = Vec::new();
    descend(mld, &rhs, &mut d, 0, &mut out);
    out
}

fn row_least(mld: &Mld, r: usize, d: &[f64]) -> f64 {
    let mut least = 0.0;
    for (j, &a) in mld.E2.row(r).iter().enumerate() {
        least += if d[j].is_nan() { a.min(0.0) } else { a * d[j] };
    }
    for (k, &a) in mld.E3.row(r).iter().enumerate() {
        if a != 0.0 {
            least += (a * mld.zl[k]).min(a * mld.zu[k]);
        }
    }
    least
}

fn descend(mld: &Mld, rhs: &[f64], d: &mut Vec<f64>, k: usize, out: &mut Vec<Solution>) {
    for r in 0..mld.ne {
        if row_least(mld, r, d) > rhs[r] + 1e-9 * (1.0 + rhs[r].abs()) {
            return;
        }
    }
    if k == mld.nd {
        if let Some(z) = z_at(mld, rhs, d) {
            out.push(Solution { d: d.clone(), z });
        }
        return;
    }
    for v in [0.0, 1.0] {
        d[k] = v;
        descend(mld, rhs, d, k + 1, out);
    }
    d[k] = f64::NAN;
}

fn z_at(mld: &Mld, rhs: &[f64], d: &[f64]) -> Option<Vec<f64>> {
    let nz = mld.nz;
    let mut b = rhs.to_vec();
    let mut e2d = vec![0.0; mld.ne];
    mld.E2.mul_add(d, &mut e2d);
    for (bi, v) in b.iter_mut().zip(&e2d) {
        *bi -= v;
    }
    if nz == 0 {
        return b
            .iter()
            .all(|&v| v >= -1e-9 * (1.0 + v.abs()))
            .then(Vec::new);
    }
    let mut lp = Lp::new(nz);
    for r in 0..mld.ne {
        let t: Vec<(usize, f64)> = mld
            .E3
            .row(r)
            .iter()
            .enumerate()
            .filter(|(_, a)| **a != 0.0)
            .map(|(k, &a)| (k, a))
            .collect();
        if t.is_empty() {
            if b[r] < -1e-9 * (1.0 + b[r].abs()) {
                return None;
            }
            continue;
        }
        lp.le(t, b[r]);
    }
    for k in 0..nz {
        lp.bound(k, mld.zl[k], mld.zu[k]);
    }
    let LpOutcome::Optimal { x: z, .. } = lp.minimize(&vec![0.0; nz]) else {
        return None;
    };
    // the rows tight at the LP's point pin z (a well-posed MLD): solve them exactly
    let tight: Vec<usize> = (0..mld.ne)
        .filter(|&r| {
            let act: f64 = mld.E3.row(r).iter().zip(&z).map(|(a, v)| a * v).sum();
            mld.E3.row(r).iter().any(|a| *a != 0.0) && b[r] - act < 1e-8 * (1.0 + b[r].abs())
        })
        .collect();
    let mut n = vec![vec![0.0; nz + 1]; nz];
    for &r in &tight {
        let a = mld.E3.row(r);
        for i in 0..nz {
            for j in 0..nz {
                n[i][j] += a[i] * a[j];
            }
            n[i][nz] += a[i] * b[r];
        }
    }
    // keep the LP's point where the tight rows do not pin z or the solve breaks a row
    let Some(polished) = gauss(n) else {
        return Some(z);
    };
    let ok = (0..mld.ne).all(|r| {
        let act: f64 = mld
            .E3
            .row(r)
            .iter()
            .zip(&polished)
            .map(|(a, v)| a * v)
            .sum();
        act <= b[r] + 1e-9 * (1.0 + b[r].abs())
    });
    Some(if ok { polished } else { z })
}

/// Solve the augmented system `[N | r]` by Gaussian elimination with partial pivoting.
fn gauss(mut m: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let n = m.len();
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].abs() <= 1e-14 * scale {
            return None;
        }
        m.swap(c, p);
        for i in 0..n {
            if i != c {
                let f = m[i][c] / m[c][c];
                for j in c..=n {
                    m[i][j] -= f * m[c][j];
                }
            }
        }
    }
    Some((0..n).map(|i| m[i][n] / m[i][i]).collect())
}

/// The model's own meaning at (x, u) (`compiler::eval`, straight from the IR): next state and
/// outputs in MLD order, or `None` when a MUST item fails (or the definitions form a cycle).
pub fn meaning(c: &compiler::Compiled, x: &[f64], u: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    use compiler::mld::VecKind;
    let ev = compiler::eval::Evaluator::new(&c.model).ok()?;
    let mut given = vec![0.0; c.model.vars.len()];
    for (v, s) in c.mld.var_slots.iter().enumerate() {
        match s.vec {
            VecKind::X => given[v] = x[s.index],
            VecKind::U => given[v] = u[s.index],
            _ => {}
        }
    }
    let e = ev.eval(&given);
    if !e.must_holds() {
        return None;
    }
    let mut xn = vec![0.0; c.mld.nx];
    let mut y = vec![0.0; c.mld.ny];
    for (v, s) in c.mld.var_slots.iter().enumerate() {
        match s.vec {
            VecKind::X => xn[s.index] = e.next[v],
            VecKind::Y => y[s.index] = e.values[v],
            _ => {}
        }
    }
    Some((xn, y))
}
