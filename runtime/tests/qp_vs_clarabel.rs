//! Our dual active-set QP against clarabel on random strictly convex QPs and MPC-like QPs:
//! same status, objective within 1e-8 relative, x close.
#![allow(non_snake_case)]

mod common;

use common::randn;
use nalgebra::{DMatrix, DVector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use runtime::qp::{
    ActiveConstraint, ActiveSetSettings, ActiveSetSolver, ClarabelQp, DenseQp, QpSolver, QpStatus,
    RowGrouping,
};

const INF: f64 = f64::INFINITY;

/// A random strictly convex QP, feasible by construction around a random point x0
/// (mixed equality, two-sided, one-sided and free rows; some free variables).
fn random_qp(rng: &mut SmallRng, n: usize, m: usize) -> DenseQp {
    let G = DMatrix::from_fn(n, n, |_, _| randn(rng));
    let H = &G * G.transpose() + DMatrix::identity(n, n) * 0.1;
    let f = DVector::from_fn(n, |_, _| 3.0 * randn(rng));
    let A = DMatrix::from_fn(m, n, |_, _| randn(rng));
    let x0 = DVector::from_fn(n, |_, _| randn(rng));
    let ax = &A * &x0;
    let mut bl = DVector::zeros(m);
    let mut bu = DVector::zeros(m);
    for i in 0..m {
        let k: u32 = rng.random_range(0..10);
        let w1 = rng.random::<f64>();
        let w2 = rng.random::<f64>();
        let (l, u) = match k {
            0 => (ax[i], ax[i]),
            1..=3 => (ax[i] - w1, ax[i] + w2),
            4..=6 => (-INF, ax[i] + w2),
            7..=8 => (ax[i] - w1, INF),
            _ => (-INF, INF),
        };
        bl[i] = l;
        bu[i] = u;
    }
    let mut lb = DVector::zeros(n);
    let mut ub = DVector::zeros(n);
    for i in 0..n {
        if rng.random_bool(0.2) {
            lb[i] = -INF;
            ub[i] = INF;
        } else {
            lb[i] = x0[i] - rng.random::<f64>();
            ub[i] = x0[i] + rng.random::<f64>();
        }
    }
    DenseQp {
        H,
        f,
        A,
        bl,
        bu,
        lb,
        ub,
    }
}

/// Make a feasible QP infeasible: a row that contradicts another (or the bounds).
fn make_infeasible(rng: &mut SmallRng, qp: &mut DenseQp) {
    let n = qp.n();
    let m = qp.m();
    match rng.random_range(0..3) {
        0 => {
            // a row and its negative with incompatible bounds: a'x <= 1, a'x >= 2
            let a = DVector::from_fn(n, |_, _| randn(rng));
            let mut A = qp.A.clone().insert_rows(m, 2, 0.0);
            for j in 0..n {
                A[(m, j)] = a[j];
                A[(m + 1, j)] = -a[j];
            }
            qp.A = A;
            qp.bl = qp.bl.clone().insert_rows(m, 2, -INF);
            qp.bu = qp.bu.clone().insert_rows(m, 2, 0.0);
            qp.bu[m] = 1.0;
            qp.bu[m + 1] = -2.0;
        }
        1 => {
            // sum of variables beyond what the box allows
            for i in 0..n {
                qp.lb[i] = -1.0;
                qp.ub[i] = 1.0;
            }
            let mut A = qp.A.clone().insert_rows(m, 1, 1.0);
            for j in 0..n {
                A[(m, j)] = 1.0;
            }
            qp.A = A;
            qp.bl = qp.bl.clone().insert_rows(m, 1, n as f64 + 0.5);
            qp.bu = qp.bu.clone().insert_rows(m, 1, INF);
        }
        _ => {
            // two inconsistent equalities on the same combination
            let a = DVector::from_fn(n, |_, _| randn(rng));
            let mut A = qp.A.clone().insert_rows(m, 2, 0.0);
            for j in 0..n {
                A[(m, j)] = a[j];
                A[(m + 1, j)] = 2.0 * a[j];
            }
            qp.A = A;
            qp.bl = qp.bl.clone().insert_rows(m, 2, 1.0);
            qp.bu = qp.bu.clone().insert_rows(m, 2, 1.0);
            qp.bl[m + 1] = 3.0;
            qp.bu[m + 1] = 3.0;
        }
    }
}

/// A condensed MPC QP for a chain of double integrators: inputs u_0..u_{N-1} (nu each),
/// x_{k+1} = Ad x_k + Bd u_k, box on inputs, states within bounds, terminal box.
/// `inside`: start well inside the state box (all 60 seeded cases of `qp_mpc_vs_clarabel` are
/// then feasible, and that test requires it); else anywhere (some are infeasible).
pub fn mpc_qp(rng: &mut SmallRng, nx2: usize, N: usize, inside: bool) -> DenseQp {
    let nx = 2 * nx2;
    let nu = nx2;
    let dt = 0.1;
    let mut Ad = DMatrix::<f64>::identity(nx, nx);
    let mut Bd = DMatrix::<f64>::zeros(nx, nu);
    for i in 0..nx2 {
        Ad[(2 * i, 2 * i + 1)] = dt;
        Bd[(2 * i, i)] = 0.5 * dt * dt;
        Bd[(2 * i + 1, i)] = dt;
    }
    let x0 = DVector::from_fn(nx, |_, _| {
        let v = randn(rng);
        if inside {
            (1.5 * v).clamp(-2.5, 2.5)
        } else {
            3.0 * v
        }
    });
    let n = nu * N;
    // prediction: x_k = Ad^k x0 + sum_j Ad^{k-1-j} Bd u_j
    let mut S = DMatrix::<f64>::zeros(nx * N, n);
    let mut T = DMatrix::<f64>::zeros(nx * N, nx);
    let mut Ap = DMatrix::<f64>::identity(nx, nx);
    for k in 0..N {
        Ap = &Ad * &Ap;
        T.view_mut((k * nx, 0), (nx, nx)).copy_from(&Ap);
        for j in 0..=k {
            let mut M = Bd.clone();
            for _ in 0..(k - j) {
                M = &Ad * &M;
            }
            S.view_mut((k * nx, j * nu), (nx, nu)).copy_from(&M);
        }
    }
    let Q = 1.0;
    let R = 0.1;
    let H = S.transpose() * &S * (2.0 * Q) + DMatrix::identity(n, n) * (2.0 * R);
    let free = &T * &x0;
    let f = S.transpose() * &free * (2.0 * Q);
    let umax = 1.0 + rng.random::<f64>();
    let xmax = 4.0;
    let A = S.clone();
    let bl = DVector::from_fn(nx * N, |i, _| -xmax - free[i]);
    let bu = DVector::from_fn(nx * N, |i, _| xmax - free[i]);
    DenseQp {
        H: 0.5 * (&H + H.transpose()),
        f,
        A,
        bl,
        bu,
        lb: DVector::from_element(n, -umax),
        ub: DVector::from_element(n, umax),
    }
}

fn compare(qp: &DenseQp, ours: &mut ActiveSetSolver, label: &str) -> QpStatus {
    let a = ours.solve(qp);
    let c = ClarabelQp::new().solve(qp);
    check_pair(qp, &a, &c, label, 1e-5)
}

/// Same status; when optimal, objective within 1e-8 relative, `x` within `xtol (1 + |x|)`,
/// feasible within 1e-7.
fn check_pair(
    qp: &DenseQp,
    a: &runtime::qp::QpSolution,
    c: &runtime::qp::QpSolution,
    label: &str,
    xtol: f64,
) -> QpStatus {
    assert_eq!(
        a.status, c.status,
        "{label}: status ours {:?} clarabel {:?}",
        a.status, c.status
    );
    if a.status == QpStatus::Optimal {
        let scale = 1.0f64.max(c.objective.abs());
        assert!(
            (a.objective - c.objective).abs() <= 1e-8 * scale,
            "{label}: objective ours {} clarabel {} (diff {:e})",
            a.objective,
            c.objective,
            a.objective - c.objective
        );
        let dx = (&a.x - &c.x).amax();
        assert!(
            dx <= xtol * (1.0 + c.x.amax()),
            "{label}: |x - x_clarabel| = {dx:e}"
        );
        assert!(
            qp.max_violation(&a.x) <= 1e-7,
            "{label}: violation {:e}",
            qp.max_violation(&a.x)
        );
    }
    a.status
}

#[test]
fn qp_random_feasible_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(1);
    let mut ours = ActiveSetSolver::default();
    let mut optimal = 0;
    for case in 0..300 {
        let n = rng.random_range(1..=15);
        let m = rng.random_range(0..=3 * n);
        let qp = random_qp(&mut rng, n, m);
        if compare(&qp, &mut ours, &format!("case {case} n {n} m {m}")) == QpStatus::Optimal {
            optimal += 1;
        }
    }
    assert_eq!(optimal, 300);
}

#[test]
fn qp_random_infeasible_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(2);
    let mut ours = ActiveSetSolver::default();
    for case in 0..150 {
        let n = rng.random_range(2..=12);
        let m = rng.random_range(0..=2 * n);
        let mut qp = random_qp(&mut rng, n, m);
        make_infeasible(&mut rng, &mut qp);
        let st = compare(&qp, &mut ours, &format!("infeasible case {case} n {n}"));
        assert_eq!(st, QpStatus::Infeasible, "case {case}");
    }
}

#[test]
fn qp_mpc_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(3);
    let mut ours = ActiveSetSolver::default();
    for case in 0..60 {
        let nx2 = rng.random_range(1..=3);
        let N = rng.random_range(3..=12);
        let qp = mpc_qp(&mut rng, nx2, N, true);
        // every MPC QP here is feasible: agreeing on a failure would prove nothing
        let st = compare(&qp, &mut ours, &format!("mpc case {case}"));
        assert_eq!(st, QpStatus::Optimal, "mpc case {case}");
    }
}

#[test]
fn qp_warm_start_sequence_matches_cold() {
    // Receding-horizon-like sequence: same H and A, changing f and bounds.
    let mut rng = SmallRng::seed_from_u64(4);
    let base = mpc_qp(&mut rng, 2, 10, false);
    let mut warm = ActiveSetSolver::default();
    let mut cold = ActiveSetSolver::new(ActiveSetSettings {
        warm_start: false,
        ..Default::default()
    });
    let mut warm_iters = 0;
    let mut cold_iters = 0;
    for step in 0..50 {
        let mut qp = base.clone();
        let s = 0.02 * step as f64;
        for i in 0..qp.n() {
            qp.f[i] += s * ((i as f64) * 0.7 + s).sin() * 5.0;
        }
        let a = warm.solve(&qp);
        let b = cold.solve(&qp);
        assert_eq!(a.status, b.status);
        assert!(
            (a.objective - b.objective).abs() <= 1e-9 * (1.0 + b.objective.abs()),
            "step {step}"
        );
        warm_iters += a.iterations;
        cold_iters += b.iterations;
        compare(&qp, &mut ActiveSetSolver::default(), "warm seq");
    }
    assert!(
        warm_iters < cold_iters,
        "warm {warm_iters} cold {cold_iters}"
    );
}

#[test]
fn qp_wrong_warm_start_still_optimal() {
    let mut rng = SmallRng::seed_from_u64(5);
    for case in 0..100 {
        let n = rng.random_range(2..=10);
        let m = rng.random_range(1..=2 * n);
        let qp = random_qp(&mut rng, n, m);
        // arbitrary (mostly wrong) working set, with duplicates and out-of-range rows
        let ws: Vec<ActiveConstraint> = (0..n + 2)
            .map(|_| ActiveConstraint {
                row: rng.random_range(0..n + m + 2),
                upper: rng.random_bool(0.5),
            })
            .collect();
        let a = ActiveSetSolver::default().solve_from(&qp, &ws);
        let c = ClarabelQp::new().solve(&qp);
        assert_eq!(a.status, c.status, "case {case}");
        assert!(
            (a.objective - c.objective).abs() <= 1e-8 * (1.0 + c.objective.abs()),
            "case {case}"
        );
    }
}

#[test]
fn qp_bad_input_is_a_status() {
    let mut rng = SmallRng::seed_from_u64(6);
    let qp = random_qp(&mut rng, 4, 3);
    let mut s = ActiveSetSolver::default();
    let mut q = qp.clone();
    q.H[(0, 0)] = f64::NAN;
    assert_eq!(s.solve(&q).status, QpStatus::NumericalError);
    let mut q = qp.clone();
    q.f[1] = f64::INFINITY;
    assert_eq!(s.solve(&q).status, QpStatus::NumericalError);
    let mut q = qp.clone();
    q.bl = DVector::zeros(2);
    assert_eq!(s.solve(&q).status, QpStatus::NumericalError);
    let mut q = qp.clone();
    q.lb[0] = f64::NAN;
    assert_eq!(s.solve(&q).status, QpStatus::NumericalError);
    // crossing bounds
    let mut q = qp.clone();
    q.lb[0] = 2.0;
    q.ub[0] = 1.0;
    assert_eq!(s.solve(&q).status, QpStatus::Infeasible);
    // zero row whose bounds exclude 0
    let mut q = qp.clone();
    q.A.row_mut(0).fill(0.0);
    q.bl[0] = 1.0;
    q.bu[0] = 2.0;
    assert_eq!(s.solve(&q).status, QpStatus::Infeasible);
    // and the solver is still fine afterwards
    assert_eq!(s.solve(&qp).status, ClarabelQp::new().solve(&qp).status);
}

#[test]
fn qp_semidefinite_and_lp() {
    // H = 0 (an LP) with a bounded optimum, and H = diag(1, 0) with a row.
    let lp = DenseQp {
        H: DMatrix::zeros(2, 2),
        f: DVector::from_vec(vec![-1.0, -2.0]),
        A: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        bl: DVector::from_vec(vec![-INF]),
        bu: DVector::from_vec(vec![1.5]),
        lb: DVector::zeros(2),
        ub: DVector::from_element(2, 1.0),
    };
    let a = ActiveSetSolver::default().solve(&lp);
    assert_eq!(a.status, QpStatus::Optimal);
    assert!((a.objective - (-2.5)).abs() < 1e-7, "{}", a.objective);
    let mut q = lp.clone();
    q.H[(0, 0)] = 1.0;
    let a = ActiveSetSolver::default().solve(&q);
    let c = ClarabelQp::new().solve(&q);
    assert_eq!(a.status, QpStatus::Optimal);
    assert!(
        (a.objective - c.objective).abs() < 1e-7,
        "{} {}",
        a.objective,
        c.objective
    );
    // unbounded LP
    let mut u = lp.clone();
    u.ub[1] = INF;
    u.bu[0] = INF;
    let a = ActiveSetSolver::default().solve(&u);
    assert_eq!(a.status, QpStatus::Unbounded);
}

/// Transportation LPs (`H = 0`) with costs from 1 to 1e4: demands met by capacitated
/// sources, as the node LPs of a facility-location MILP. With the proximal `eps` at 1e-6
/// whatever the costs, those in the hundreds never met the proximal stopping test (2,000 outer
/// iterations; `x` rounds at `1e-16 |f| / eps`) and their points missed rows by 5e-4.
#[test]
fn qp_lp_with_large_costs_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(11);
    let mut ours = ActiveSetSolver::default();
    for case in 0..12 {
        let (nf, nc) = (rng.random_range(2..=4), rng.random_range(3..=8));
        let n = nf * nc;
        let scale = [1.0, 100.0, 1e4][case % 3];
        let demand: Vec<f64> = (0..nc).map(|_| rng.random_range(5.0..35.0)).collect();
        let total: f64 = demand.iter().sum();
        let mut A = DMatrix::zeros(nc + nf, n);
        let (mut bl, mut bu) = (DVector::zeros(nc + nf), DVector::zeros(nc + nf));
        for c in 0..nc {
            for f in 0..nf {
                A[(c, f * nc + c)] = 1.0;
            }
            bl[c] = 1.0;
            bu[c] = 1.0;
        }
        for f in 0..nf {
            for c in 0..nc {
                A[(nc + f, f * nc + c)] = demand[c];
            }
            bl[nc + f] = -INF;
            bu[nc + f] = 1.5 * total / nf as f64;
        }
        let qp = DenseQp {
            H: DMatrix::zeros(n, n),
            f: DVector::from_fn(n, |_, _| scale * rng.random_range(1.0..10.0)),
            A,
            bl,
            bu,
            lb: DVector::zeros(n),
            ub: DVector::from_element(n, 1.0),
        };
        let a = ours.solve(&qp);
        let c = ClarabelQp::new().solve(&qp);
        assert_eq!(a.status, QpStatus::Optimal, "case {case} (costs x{scale})");
        assert_eq!(c.status, QpStatus::Optimal, "case {case}");
        assert!(
            (a.objective - c.objective).abs() <= 1e-7 * c.objective.abs(),
            "case {case} (costs x{scale}): {} against clarabel {}",
            a.objective,
            c.objective
        );
        let ax = &qp.A * &a.x;
        for r in 0..nc + nf {
            let mag: f64 = (0..n).map(|j| (qp.A[(r, j)] * a.x[j]).abs()).sum();
            let tol = 1e-7 * (1.0 + mag);
            assert!(
                ax[r] >= qp.bl[r] - tol && ax[r] <= qp.bu[r] + tol,
                "case {case} (costs x{scale}): row {r} at {} outside [{}, {}]",
                ax[r],
                qp.bl[r],
                qp.bu[r]
            );
        }
    }
}

/// A deadline that has passed ends a solve with `IterationLimit`, the proximal iterations of an
/// LP and the plain LDP of a strictly convex QP alike (the branch-and-bound's time limit inside
/// one long node solve: MIPLIB's l152lav overran a 20 s limit by 6.5 s); without one the same
/// solver solves both.
#[test]
fn qp_deadline_ends_a_solve() {
    let mut rng = SmallRng::seed_from_u64(5);
    let strictly_convex = random_qp(&mut rng, 40, 60);
    let mut lp = random_qp(&mut rng, 40, 60);
    lp.H = DMatrix::zeros(40, 40);
    lp.lb = DVector::from_element(40, -3.0);
    lp.ub = DVector::from_element(40, 3.0);
    for qp in [&strictly_convex, &lp] {
        let mut ours = ActiveSetSolver::default();
        let past = std::time::Instant::now() - std::time::Duration::from_millis(1);
        ours.set_deadline(Some(past));
        assert!(ours.past_deadline());
        let s = ours.solve(qp);
        // a solve shorter than 64 iterations may finish before the first check
        if s.status != QpStatus::Optimal {
            assert_eq!(s.status, QpStatus::IterationLimit);
        }
        ours.set_deadline(None);
        assert_eq!(ours.solve(qp).status, QpStatus::Optimal);
        let c = ClarabelQp::new().solve(qp);
        assert_eq!(c.status, QpStatus::Optimal);
    }
    // the LP runs proximal iterations: the deadline stops them before the first
    let mut ours = ActiveSetSolver::default();
    ours.set_deadline(Some(std::time::Instant::now()));
    assert_eq!(ours.solve(&lp).status, QpStatus::IterationLimit);
}

#[test]
fn qp_degenerate_vertex() {
    // many rows through one vertex (x = (1, 1)), minimizer pulled beyond it
    let k = 12;
    let mut A = DMatrix::zeros(k, 2);
    let mut bu = DVector::zeros(k);
    for i in 0..k {
        let t = (i as f64) / (k as f64) * std::f64::consts::FRAC_PI_2;
        A[(i, 0)] = t.cos();
        A[(i, 1)] = t.sin();
        bu[i] = t.cos() + t.sin();
    }
    let qp = DenseQp {
        H: DMatrix::identity(2, 2),
        f: DVector::from_vec(vec![-5.0, -5.0]),
        A,
        bl: DVector::from_element(k, -INF),
        bu,
        lb: DVector::from_element(2, -INF),
        ub: DVector::from_element(2, INF),
    };
    let a = ActiveSetSolver::default().solve(&qp);
    assert_eq!(a.status, QpStatus::Optimal);
    assert!(
        (a.x[0] - 1.0).abs() < 1e-8 && (a.x[1] - 1.0).abs() < 1e-8,
        "{:?}",
        a.x
    );
}

/// Block-structured QPs like a condensed MIQP relaxation: a dense coupled block, variables with
/// only a diagonal cost (factored alone, sparse rows of `M`), sparse rows; feasible and
/// infeasible ones.
#[test]
fn qp_sparse_block_structure_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(4);
    let mut ours = ActiveSetSolver::default();
    let mut statuses = [0usize; 2];
    for case in 0..200 {
        let n = rng.random_range(2..=25);
        let m = rng.random_range(0..=3 * n);
        let mut qp = random_qp(&mut rng, n, m);
        // decouple a random subset: zero its off-diagonal H entries, keep a positive diagonal
        let dec: Vec<bool> = (0..n).map(|_| rng.random_bool(0.6)).collect();
        for i in 0..n {
            for j in 0..n {
                if i != j && (dec[i] || dec[j]) {
                    qp.H[(i, j)] = 0.0;
                }
            }
            if dec[i] {
                qp.H[(i, i)] = 0.05 + rng.random::<f64>();
            }
        }
        // sparsify A, then re-centre the rows on the box centre xc so that it stays feasible
        for r in 0..m {
            for j in 0..n {
                if rng.random_bool(0.7) {
                    qp.A[(r, j)] = 0.0;
                }
            }
        }
        let xc = DVector::from_fn(n, |i, _| {
            if qp.lb[i].is_finite() {
                0.5 * (qp.lb[i] + qp.ub[i])
            } else {
                0.0
            }
        });
        let ac = &qp.A * &xc;
        for r in 0..m {
            let (l, u) = (qp.bl[r], qp.bu[r]);
            if l == u {
                qp.bl[r] = ac[r];
                qp.bu[r] = ac[r];
            } else {
                if l.is_finite() {
                    qp.bl[r] = ac[r] - rng.random::<f64>();
                }
                if u.is_finite() {
                    qp.bu[r] = ac[r] + rng.random::<f64>();
                }
            }
        }
        if case % 4 == 3 {
            make_infeasible(&mut rng, &mut qp);
        }
        let st = compare(&qp, &mut ours, &format!("sparse case {case} n {n} m {m}"));
        statuses[usize::from(st == QpStatus::Optimal)] += 1;
    }
    // both outcomes must occur, or the test checks less than it claims
    assert!(statuses[0] > 10 && statuses[1] > 100, "{statuses:?}");
}

/// Fixed decoupled variables (substituted out of the factorization, e.g. fixed binaries) in
/// sequences of solves on one solver whose bounds change between solves, as in
/// branch-and-bound: fixings come and go (lazy and full re-masking, refactors), rows whose
/// variables are all fixed (satisfied or not), and warm starts from the previous solve.
#[test]
fn qp_fixed_decoupled_sequences_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(5);
    let mut statuses = [0usize; 2];
    let mut uncertified = 0usize;
    let cases: usize = std::env::var("HYSC_QP_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    for case in 0..cases {
        let n = rng.random_range(3..=30);
        let m = rng.random_range(1..=2 * n);
        let mut base = random_qp(&mut rng, n, m);
        let dec: Vec<bool> = (0..n).map(|_| rng.random_bool(0.6)).collect();
        for i in 0..n {
            for j in 0..n {
                if i != j && (dec[i] || dec[j]) {
                    base.H[(i, j)] = 0.0;
                }
            }
            if dec[i] {
                base.H[(i, i)] = 0.01 + rng.random::<f64>();
                base.lb[i] = 0.0;
                base.ub[i] = 1.0;
            }
        }
        for r in 0..m {
            for j in 0..n {
                if rng.random_bool(0.6) {
                    base.A[(r, j)] = 0.0;
                }
            }
        }
        // rows around the point with the decoupled variables at 0.5: mostly feasible
        let xc = DVector::from_fn(n, |i, _| {
            if dec[i] {
                0.5
            } else if base.lb[i].is_finite() {
                0.5 * (base.lb[i] + base.ub[i])
            } else {
                0.0
            }
        });
        let ac = &base.A * &xc;
        for r in 0..m {
            let w = 1.0 + rng.random::<f64>();
            base.bl[r] = if rng.random_bool(0.5) {
                ac[r] - w
            } else {
                -INF
            };
            base.bu[r] = ac[r] + w;
        }
        let mut ours = ActiveSetSolver::default();
        for step in 0..12 {
            let mut qp = base.clone();
            for (i, &di) in dec.iter().enumerate() {
                if di && rng.random_bool(0.5) {
                    let v = f64::from(u8::from(rng.random_bool(0.5)));
                    qp.lb[i] = v;
                    qp.ub[i] = v;
                }
            }
            // a cycling dual iteration on a degenerate infeasible problem ends in
            // NumericalError (never a wrong answer); it must stay rare
            let a = ours.solve(&qp);
            let c = ClarabelQp::new().solve(&qp);
            if a.status == QpStatus::NumericalError {
                // case 88 step 8 filled all remaining dimensions of the substituted LDP and then
                // took a dependent row for independent (rounded pivot 2e-9): it must be certified
                assert!(
                    (case, step) != (88, 8),
                    "fixed case 88 step 8: NumericalError (working set above the dimension?)"
                );
                assert_eq!(
                    c.status,
                    QpStatus::Infeasible,
                    "fixed case {case} step {step}"
                );
                uncertified += 1;
                continue;
            }
            // curvatures down to 0.01 leave x determined to about 1e-4 by an objective
            // agreeing to 1e-8
            let label = format!("fixed case {case} step {step} n {n}");
            let st = check_pair(&qp, &a, &c, &label, 1e-4);
            statuses[usize::from(st == QpStatus::Optimal)] += 1;
        }
    }
    assert!(statuses[0] > 20 && statuses[1] > 200, "{statuses:?}");
    let total = statuses[0] + statuses[1] + uncertified;
    println!(
        "optimal {}, infeasible {}, NumericalError (clarabel: infeasible) {uncertified}",
        statuses[1], statuses[0]
    );
    assert!(
        uncertified * 100 <= total,
        "{uncertified} of {total} solves ended in NumericalError"
    );
}

/// A condensed-MIQP-like QP whose rows share a few directions on the coupled block (as the two
/// rows of an `AD` item, or one face of several obstacles over the same predicted position),
/// each scaled and with its own decoupled entries (big-M coefficients on [0, 1] variables):
/// the grouped row representation (`RowGrouping`).
fn grouped_qp(rng: &mut SmallRng) -> (DenseQp, Vec<bool>) {
    let c = rng.random_range(2..=8);
    let d = rng.random_range(2..=40);
    let n = c + d;
    let mut qp = random_qp(rng, n, 0);
    let dec: Vec<bool> = (0..n).map(|i| i >= c).collect();
    for i in 0..n {
        for j in 0..n {
            if i != j && (dec[i] || dec[j]) {
                qp.H[(i, j)] = 0.0;
            }
        }
        if dec[i] {
            qp.H[(i, i)] = 0.01 + rng.random::<f64>();
            qp.lb[i] = 0.0;
            qp.ub[i] = 1.0;
        }
    }
    let ndir = rng.random_range(1..=4);
    let dirs: Vec<Vec<f64>> = (0..ndir)
        .map(|_| {
            (0..c)
                .map(|_| {
                    if rng.random_bool(0.6) {
                        randn(rng)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let m = rng.random_range(ndir..=6 * ndir + 3 * c);
    let mut A = DMatrix::zeros(m, n);
    for r in 0..m {
        if r % 5 != 4 {
            let k = rng.random_range(0..ndir);
            let s =
                if rng.random_bool(0.5) { -1.0 } else { 1.0 } * (0.2 + 3.0 * rng.random::<f64>());
            for q in 0..c {
                A[(r, q)] = s * dirs[k][q];
            }
        }
        for _ in 0..rng.random_range(0..=3) {
            let j = rng.random_range(c..n);
            A[(r, j)] = 10.0 * randn(rng);
        }
    }
    let xc = DVector::from_fn(n, |i, _| if dec[i] { 0.5 } else { 0.0 });
    let ac = &A * &xc;
    let mut bl = DVector::from_element(m, -INF);
    let mut bu = DVector::from_element(m, INF);
    for r in 0..m {
        let w = 0.5 + 2.0 * rng.random::<f64>();
        if rng.random_bool(0.5) {
            bl[r] = ac[r] - w;
        }
        bu[r] = ac[r] + w;
    }
    qp.A = A;
    qp.bl = bl;
    qp.bu = bu;
    (qp, dec)
}

/// Grouped rows (automatic and forced) and ungrouped ones against clarabel, over sequences of
/// fixings of the decoupled variables on one solver (masking, warm starts).
#[test]
fn qp_grouped_rows_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(6);
    let mut statuses = [0usize; 2];
    let mut grouped = 0usize;
    let mut uncertified = 0usize;
    for case in 0..120 {
        let (base, dec) = grouped_qp(&mut rng);
        let mut solvers: Vec<ActiveSetSolver> =
            [RowGrouping::Auto, RowGrouping::Always, RowGrouping::Never]
                .into_iter()
                .map(|g| {
                    ActiveSetSolver::new(ActiveSetSettings {
                        row_grouping: g,
                        ..Default::default()
                    })
                })
                .collect();
        for step in 0..6 {
            let mut qp = base.clone();
            if step > 0 {
                for (i, &di) in dec.iter().enumerate() {
                    if di && rng.random_bool(0.4) {
                        let v = f64::from(u8::from(rng.random_bool(0.5)));
                        qp.lb[i] = v;
                        qp.ub[i] = v;
                    }
                }
            }
            let c = ClarabelQp::new().solve(&qp);
            if c.status == QpStatus::Optimal && qp.max_violation(&c.x) > 1e-6 {
                // an inaccurate reference (seen once: "optimal" with a violation of 38, where
                // all three of ours find the problem infeasible) decides nothing
                continue;
            }
            for (s, ours) in solvers.iter_mut().enumerate() {
                let a = ours.solve(&qp);
                if s == 1 {
                    assert!(
                        ours.row_directions().is_some(),
                        "case {case}: Always must group"
                    );
                }
                if s == 2 {
                    assert!(ours.row_directions().is_none());
                }
                if s == 0 && step == 0 && ours.row_directions().is_some() {
                    grouped += 1;
                }
                if a.status == QpStatus::NumericalError && c.status == QpStatus::Infeasible {
                    uncertified += 1;
                    continue;
                }
                let label = format!("grouped case {case} step {step} solver {s}");
                let st = check_pair(&qp, &a, &c, &label, 1e-4);
                statuses[usize::from(st == QpStatus::Optimal)] += 1;
            }
        }
    }
    println!("{statuses:?} grouped (auto) {grouped} uncertified {uncertified}");
    assert!(statuses[0] > 20 && statuses[1] > 500, "{statuses:?}");
    assert!(grouped > 30, "Auto grouped only {grouped} of 120 problems");
    assert!(
        uncertified * 100 <= statuses[0] + statuses[1],
        "{uncertified} NumericalError"
    );
}

/// `restrict_rows` at a root box, then solves at boxes inside it (decoupled [0, 1] variables
/// fixed at random, as branch-and-bound nodes): the same solutions as clarabel, with rows that
/// the root box satisfies left out; a new load counts every row again.
#[test]
fn qp_restricted_rows_inside_the_root_box_vs_clarabel() {
    let mut rng = SmallRng::seed_from_u64(17);
    let mut left_out = 0usize;
    let mut solves = 0usize;
    for case in 0..40 {
        let nc = rng.random_range(1..=5);
        let nd = rng.random_range(2..=12);
        let n = nc + nd;
        let m = rng.random_range(2..=3 * n);
        let mut H = DMatrix::zeros(n, n);
        let g = DMatrix::from_fn(nc, nc, |_, _| randn(&mut rng));
        let hc = &g * g.transpose() + DMatrix::identity(nc, nc);
        H.view_mut((0, 0), (nc, nc)).copy_from(&hc);
        for j in nc..n {
            H[(j, j)] = 0.05 + rng.random::<f64>();
        }
        let f = DVector::from_fn(n, |_, _| randn(&mut rng));
        let mut A = DMatrix::from_fn(m, n, |_, _| {
            if rng.random_bool(0.5) {
                randn(&mut rng)
            } else {
                0.0
            }
        });
        let lb = DVector::from_fn(n, |i, _| if i < nc { -2.0 } else { 0.0 });
        let ub = DVector::from_fn(n, |i, _| if i < nc { 2.0 } else { 1.0 });
        // the root box's activity range per row: a third of the rows wider than it (left out),
        // the rest cutting it around the box's centre
        let mut bl = DVector::zeros(m);
        let mut bu = DVector::zeros(m);
        for r in 0..m {
            if A.row(r).iter().all(|v| *v == 0.0) {
                A[(r, 0)] = 1.0;
            }
            let (mut amin, mut amax, mut mid) = (0.0, 0.0, 0.0);
            for j in 0..n {
                let (a, b) = (A[(r, j)] * lb[j], A[(r, j)] * ub[j]);
                amin += a.min(b);
                amax += a.max(b);
                mid += 0.5 * (a + b);
            }
            if r % 3 == 0 {
                bl[r] = if rng.random_bool(0.5) {
                    amin - 0.5
                } else {
                    -INF
                };
                bu[r] = amax + 0.5;
            } else {
                let w = 0.3 * (amax - amin) * rng.random::<f64>();
                bl[r] = if rng.random_bool(0.5) {
                    mid - w - 0.1
                } else {
                    -INF
                };
                bu[r] = mid + w + 0.1;
            }
        }
        let base = DenseQp {
            H,
            f,
            A,
            bl,
            bu,
            lb,
            ub,
        };
        let mut ours = ActiveSetSolver::default();
        assert!(ours.load(
            n,
            m,
            base.H.as_slice(),
            base.f.as_slice(),
            base.A.as_slice()
        ));
        ours.load_bounds(
            base.lb.as_slice(),
            base.ub.as_slice(),
            base.bl.as_slice(),
            base.bu.as_slice(),
        );
        let k = ours.restrict_rows();
        assert_eq!(ours.live_rows(), n + m - k);
        assert!(k >= m.div_ceil(3), "case {case}: {k} rows left out of {m}");
        left_out += k;
        for step in 0..8 {
            let mut qp = base.clone();
            for j in nc..n {
                if rng.random_bool(0.4) {
                    let v = f64::from(u8::from(rng.random_bool(0.5)));
                    qp.lb[j] = v;
                    qp.ub[j] = v;
                }
                ours.set_row_bounds(j, qp.lb[j], qp.ub[j]);
            }
            let st = ours.solve_rows(INF);
            let a = runtime::qp::QpSolution {
                status: match st {
                    runtime::qp::LdpStatus::Optimal => QpStatus::Optimal,
                    runtime::qp::LdpStatus::Infeasible => QpStatus::Infeasible,
                    other => panic!("case {case} step {step}: {other:?}"),
                },
                objective: ours.objective(),
                x: DVector::from_column_slice(ours.x()),
                iterations: ours.iterations(),
            };
            let c = ClarabelQp::new().solve(&qp);
            check_pair(
                &qp,
                &a,
                &c,
                &format!("restricted case {case} step {step}"),
                1e-4,
            );
            solves += 1;
        }
        // a new load (same data) restores every row: wider bounds are safe again
        assert!(ours.load(
            n,
            m,
            base.H.as_slice(),
            base.f.as_slice(),
            base.A.as_slice()
        ));
        assert_eq!(ours.live_rows(), n + m, "case {case}");
    }
    assert!(left_out > 100 && solves == 320, "{left_out} {solves}");
}
