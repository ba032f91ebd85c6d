//! The outputs of `hysc mpc`: the closed loop on the MLD as a CSV table (one row per step) and
//! a summary for people.

use crate::mpc::hybrid::ClosedLoopResult;
use compiler::mld::Names;
use std::fmt::Write as _;

/// A CSV number: Rust's shortest form, `nan` for anything not finite (what CSV readers take).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "nan".to_string()
    }
}

/// `trajectory.csv`: `k`, the state, input and output by name, then the step's status,
/// objective, nodes, solve time (s), QP iterations and which input was applied.
pub fn trajectory_csv(names: &Names, res: &ClosedLoopResult) -> String {
    let mut csv = String::from("k");
    for name in names.x.iter().chain(&names.u).chain(&names.y) {
        csv.push(',');
        csv.push_str(name);
    }
    csv.push_str(",status,objective,nodes,solve_time_s,qp_iterations,applied\n");
    for r in &res.records {
        let _ = write!(csv, "{}", r.k);
        for v in r.x.iter().chain(&r.u).chain(&r.y) {
            let _ = write!(csv, ",{}", num(*v));
        }
        let _ = writeln!(
            csv,
            ",{},{},{},{},{},{}",
            r.status.as_str(),
            num(r.objective),
            r.nodes,
            r.solve_time_s,
            r.qp_iterations,
            r.applied.as_str()
        );
    }
    csv
}

/// Two lines: the steps with their fallbacks and limits, solve times (median, max) and nodes;
/// the final state by name.
pub fn closed_loop_summary(names: &Names, res: &ClosedLoopResult) -> String {
    let mut times: Vec<f64> = res.records.iter().map(|r| r.solve_time_s * 1e3).collect();
    times.sort_by(|a, b| a.total_cmp(b));
    let med = times.get(times.len() / 2).copied().unwrap_or(0.0);
    let max = times.last().copied().unwrap_or(0.0);
    let nodes: usize = res.records.iter().map(|r| r.nodes).sum();
    let fin: Vec<String> = names
        .x
        .iter()
        .zip(&res.final_x)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    format!(
        "{} steps: fallbacks {}, infeasible {}, limit hit {}; solve time median {med:.3} ms, \
         max {max:.3} ms; nodes {nodes} in total\nfinal state: {}\n",
        res.records.len(),
        res.fallbacks,
        res.infeasible,
        res.limited,
        fin.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::miqp::MiqpStatus;
    use crate::mpc::hybrid::{Applied, StepRecord};

    #[test]
    fn csv_and_summary_name_every_column() {
        let names = Names {
            x: vec!["T".into()],
            u: vec!["q".into()],
            y: vec!["y".into()],
            ..Default::default()
        };
        let rec = |k: usize, t: f64, objective: f64, applied| StepRecord {
            k,
            x: vec![1.5],
            u: vec![-0.25],
            y: vec![f64::INFINITY],
            status: MiqpStatus::Optimal,
            applied,
            objective,
            nodes: 3,
            qp_iterations: 7,
            solve_time_s: t,
        };
        let res = ClosedLoopResult {
            records: vec![
                rec(0, 0.002, 2.0, Applied::Plan),
                rec(1, 0.001, f64::NAN, Applied::Hold),
            ],
            final_x: vec![0.123456],
            fallbacks: 1,
            infeasible: 0,
            limited: 0,
        };
        assert_eq!(
            trajectory_csv(&names, &res),
            "k,T,q,y,status,objective,nodes,solve_time_s,qp_iterations,applied\n\
             0,1.5,-0.25,nan,optimal,2,3,0.002,7,plan\n\
             1,1.5,-0.25,nan,optimal,nan,3,0.001,7,hold\n"
        );
        assert_eq!(
            closed_loop_summary(&names, &res),
            "2 steps: fallbacks 1, infeasible 0, limit hit 0; solve time median 2.000 ms, max \
             2.000 ms; nodes 6 in total\nfinal state: T = 0.1235\n"
        );
    }
}
