//! The Lagrangian bounds of `ActiveSetSolver` for QPs whose decoupled [0, 1] variables
//! ("binaries") carry `h/2 (x^2 - x)` (the regularization of a big-M MIQP): both the plain
//! `linearized_binary_bound` and the bounds after proximal steps (`recenter_binaries`, then a
//! re-solve) must stay below
//! the relaxation of the linearized objective (`x^2 -> x`, i.e. the term removed), computed
//! independently by clarabel; the refinement must close most of the gap the regularization
//! leaves.
#![allow(non_snake_case)]

mod common;

use common::randn;
use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::qp::{ActiveSetSolver, ClarabelQp, DenseQp, LdpStatus, QpSolver, QpStatus};

const INF: f64 = f64::INFINITY;

/// A QP with `c` coupled continuous variables (dense `H`, box) and `d` binaries relaxed to
/// [0, 1] with `h_j/2 (x_j^2 - x_j) + q_j x_j`, rows `a'x_C + big-M entries` around a feasible
/// point. Returns the regularized QP, the linearized one and the binary marks.
fn instance(rng: &mut SmallRng) -> (DenseQp, DenseQp, Vec<bool>) {
    let c = rng.random_range(1..=6);
    let d = rng.random_range(2..=25);
    let n = c + d;
    let G = DMatrix::from_fn(c, c, |_, _| randn(rng));
    let Hc = &G * G.transpose() + DMatrix::identity(c, c) * 0.1;
    let mut H = DMatrix::zeros(n, n);
    let mut Hlin = DMatrix::zeros(n, n);
    for i in 0..c {
        for j in 0..c {
            H[(i, j)] = Hc[(i, j)];
            Hlin[(i, j)] = Hc[(i, j)];
        }
    }
    let mut f = DVector::zeros(n);
    let mut flin = DVector::zeros(n);
    for i in 0..c {
        f[i] = 3.0 * randn(rng);
        flin[i] = f[i];
    }
    let is_bin: Vec<bool> = (0..n).map(|i| i >= c).collect();
    for j in c..n {
        let h = 10f64.powf(-3.0 + 2.0 * rng.random::<f64>());
        let q = if rng.random_bool(0.5) {
            0.0
        } else {
            0.2 * randn(rng)
        };
        H[(j, j)] = h;
        f[j] = q - 0.5 * h;
        flin[j] = q;
    }
    let m = rng.random_range(1..=3 * d);
    let mut A = DMatrix::zeros(m, n);
    for r in 0..m {
        for q in 0..c {
            if rng.random_bool(0.7) {
                A[(r, q)] = randn(rng);
            }
        }
        for _ in 0..rng.random_range(1..=3) {
            let j = rng.random_range(c..n);
            A[(r, j)] = 5.0 * randn(rng);
        }
    }
    let xc = DVector::from_fn(n, |i, _| if i >= c { 0.5 } else { 0.0 });
    let ac = &A * &xc;
    let mut bl = DVector::from_element(m, -INF);
    let mut bu = DVector::from_element(m, INF);
    for r in 0..m {
        let w = 0.2 + rng.random::<f64>();
        if rng.random_bool(0.5) {
            bl[r] = ac[r] - w;
        }
        bu[r] = ac[r] + w;
    }
    let lb = DVector::from_fn(n, |i, _| if i >= c { 0.0 } else { -5.0 });
    let ub = DVector::from_fn(n, |i, _| if i >= c { 1.0 } else { 5.0 });
    let reg = DenseQp {
        H,
        f,
        A: A.clone(),
        bl: bl.clone(),
        bu: bu.clone(),
        lb: lb.clone(),
        ub: ub.clone(),
    };
    let lin = DenseQp {
        H: Hlin,
        f: flin,
        A,
        bl,
        bu,
        lb,
        ub,
    };
    (reg, lin, is_bin)
}

#[test]
fn binary_bounds_below_linearized_relaxation_and_refinement_closes_the_gap() {
    let mut rng = SmallRng::seed_from_u64(11);
    let mut ours = ActiveSetSolver::default();
    let (mut cases, mut gapped, mut closed) = (0usize, 0usize, 0usize);
    let mut closure_sum = 0.0;
    for case in 0..300 {
        let (reg, lin, is_bin) = instance(&mut rng);
        let truth = ClarabelQp::new().solve(&lin);
        if truth.status != QpStatus::Optimal || lin.max_violation(&truth.x) > 1e-7 {
            continue;
        }
        let a = ours.solve(&reg);
        assert_eq!(a.status, QpStatus::Optimal, "case {case}");
        let plain = ours.linearized_binary_bound(&is_bin).expect("definite H");
        // proximal steps as the branch-and-bound takes them: re-center, re-solve, bound
        let mut refined = plain;
        for _ in 0..30 {
            ours.recenter_binaries(&is_bin);
            assert!(ours.is_centered());
            assert_eq!(ours.solve_rows(INF), LdpStatus::Optimal, "case {case}");
            let b = ours.linearized_binary_bound(&is_bin).expect("definite H");
            let t = truth.objective;
            assert!(
                b <= t + 1e-6 * (1.0 + t.abs()),
                "case {case}: step bound {b} above {t}"
            );
            refined = refined.max(b);
        }
        ours.uncenter();
        assert!(!ours.is_centered());
        let t = truth.objective;
        let tol = 1e-6 * (1.0 + t.abs());
        assert!(plain <= t + tol, "case {case}: plain {plain} above {t}");
        assert!(
            refined <= t + tol,
            "case {case}: refined {refined} above {t}"
        );
        assert!(
            refined >= plain - 1e-12 * (1.0 + plain.abs()),
            "case {case}"
        );
        // the QP's own value is also a valid (weaker) bound
        assert!(a.objective <= t + tol, "case {case}");
        // after the refinement the solver still solves the loaded problem
        let again = ours.solve(&reg);
        assert!((again.objective - a.objective).abs() <= 1e-8 * (1.0 + a.objective.abs()));
        cases += 1;
        if t - plain > 1e-6 * (1.0 + t.abs()) {
            gapped += 1;
            let closure = (refined - plain) / (t - plain);
            closure_sum += closure;
            if closure >= 0.9 {
                closed += 1;
            }
        }
    }
    println!(
        "{cases} cases, {gapped} with a gap, {closed} closed to 90 %, mean closure {:.3}",
        closure_sum / gapped.max(1) as f64
    );
    assert!(
        cases >= 200 && gapped >= 50,
        "{cases} cases, {gapped} with a gap"
    );
    assert!(
        closed * 10 >= gapped * 8,
        "{closed} of {gapped} gaps closed to 90 %"
    );
}
