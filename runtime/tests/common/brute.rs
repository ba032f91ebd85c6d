//! Brute force: one QP per 0/1 assignment of the binaries, the reference every MIQP test
//! compares the branch-and-bound (or presolve) with.

use super::rel_violation;
use nalgebra::DVector;
use runtime::miqp::Miqp;
use runtime::qp::{ActiveSetSolver, ClarabelQp, DenseQp, QpSolver, QpStatus};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The QP solver of each assignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qp {
    /// Our dual active-set solver; a status other than optimal or infeasible fails the test.
    Ours,
    /// Our solver, and clarabel where ours ends in another status.
    OursThenClarabel,
    /// Clarabel; a status other than optimal or infeasible fails the test.
    Clarabel,
}

/// Assignments where our QP returned a point violating the rows while clarabel said
/// infeasible (counted as infeasible; tests may print the count).
static QP_DISAGREEMENTS: AtomicUsize = AtomicUsize::new(0);

/// How many assignments so far our QP called optimal at a point clarabel calls infeasible.
pub fn qp_disagreements() -> usize {
    QP_DISAGREEMENTS.load(Ordering::Relaxed)
}

/// Fix binary `bins[k]` of `qp` to bit `k` of `mask`; false when that value is outside the
/// binary's original bounds `(lb0, ub0)` (the assignment is then not possible).
pub fn fix_assignment(
    qp: &mut DenseQp,
    bins: &[usize],
    (lb0, ub0): (&DVector<f64>, &DVector<f64>),
    mask: u64,
) -> bool {
    let mut possible = true;
    for (k, &j) in bins.iter().enumerate() {
        let v = ((mask >> k) & 1) as f64;
        possible &= lb0[j] <= v && v <= ub0[j];
        qp.lb[j] = v;
        qp.ub[j] = v;
    }
    possible
}

/// The best objective of `p` over every 0/1 assignment of its binaries within their bounds,
/// and a point attaining it (`None` when no assignment is feasible).
pub fn brute_force(p: &Miqp, qp: Qp) -> Option<(f64, Vec<f64>)> {
    brute_force_each(p, qp, |_| {})
}

/// [`brute_force`], passing every feasible assignment's QP optimum (binaries exactly 0/1) to
/// `each`.
///
/// Binaries without quadratic cost get `1/2 d^2 - 1/2 d` (zero at 0 and 1) so that our QP sees
/// a positive definite `H`; the objective returned is `p`'s own at the point. A point of our QP
/// is checked against the rows (1e-7 relative); where it violates them and clarabel finds the
/// assignment infeasible it counts as infeasible ([`qp_disagreements`]), otherwise the test
/// fails.
pub fn brute_force_each(
    p: &Miqp,
    qp_choice: Qp,
    mut each: impl FnMut(&[f64]),
) -> Option<(f64, Vec<f64>)> {
    let bins = p.binaries();
    if p.n() == 0 {
        let ok = p
            .rows
            .iter()
            .all(|r| r.lo <= 1e-9 * (1.0 + r.lo.abs()) && r.hi >= -1e-9 * (1.0 + r.hi.abs()));
        if ok {
            each(&[]);
        }
        return ok.then(|| (p.c, Vec::new()));
    }
    let mut qp: DenseQp = p.dense_relaxation();
    for &j in &bins {
        if qp.H[(j, j)] == 0.0 {
            qp.H[(j, j)] = 1.0;
            qp.f[j] -= 0.5;
        }
    }
    let mut ours = ActiveSetSolver::default();
    let mut best: Option<(f64, Vec<f64>)> = None;
    let (lb0, ub0) = (qp.lb.clone(), qp.ub.clone());
    for mask in 0u64..(1u64 << bins.len()) {
        if !fix_assignment(&mut qp, &bins, (&lb0, &ub0), mask) {
            continue;
        }
        let sol = match qp_choice {
            Qp::Clarabel => ClarabelQp::new().solve(&qp),
            Qp::Ours | Qp::OursThenClarabel => {
                let sol = ours.solve(&qp);
                match sol.status {
                    QpStatus::Optimal | QpStatus::Infeasible => sol,
                    _ if qp_choice == Qp::OursThenClarabel => ClarabelQp::new().solve(&qp),
                    s => {
                        let c = ClarabelQp::new().solve(&qp);
                        let w = ActiveSetSolver::default().solve(&qp);
                        panic!(
                            "brute force QP failed: {s:?} (clarabel {:?} {}, cold {:?}) mask \
                             {mask} n {} m {}\n{qp:?}",
                            c.status,
                            c.objective,
                            w.status,
                            qp.n(),
                            qp.m()
                        )
                    }
                }
            }
        };
        match sol.status {
            QpStatus::Optimal => {
                let mut x: Vec<f64> = sol.x.iter().copied().collect();
                for &j in &bins {
                    x[j] = x[j].round();
                }
                if qp_choice != Qp::Clarabel {
                    let v = rel_violation(p, &x);
                    if v > 1e-7 {
                        // our QP claimed an infeasible point optimal: ask clarabel
                        let c = ClarabelQp::new().solve(&qp);
                        if c.status == QpStatus::Infeasible {
                            let seen = QP_DISAGREEMENTS.fetch_add(1, Ordering::Relaxed);
                            if seen == 0 {
                                // the first one, for the QP's maintainers
                                let _ = std::fs::write(
                                    std::env::temp_dir().join("brute_force_qp_disagreement.txt"),
                                    format!("violation {v} mask {mask}: {qp:?}\n"),
                                );
                            }
                            continue;
                        }
                        let xc: Vec<f64> = c.x.iter().copied().collect();
                        panic!(
                            "brute force QP point violates the rows by {v} (mask {mask}, n {}, \
                             m {}); clarabel {:?} {} violation {}\n{p:?}",
                            p.n(),
                            p.m(),
                            c.status,
                            c.objective,
                            rel_violation(p, &xc)
                        );
                    }
                }
                each(&x);
                let obj = p.objective(&x);
                if best.as_ref().is_none_or(|(b, _)| obj < *b) {
                    best = Some((obj, x));
                }
            }
            QpStatus::Infeasible => {}
            s => panic!("brute force QP failed: {s:?} ({qp_choice:?}) mask {mask}"),
        }
    }
    best
}
