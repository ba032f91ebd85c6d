//! Solve LP files with variants of the branch-and-bound settings and print status, objective,
//! nodes and time per file and variant (the objectives must agree; the nodes say which setting
//! helps on which problem).
//!
//! Run: `cargo run --release -p runtime --example miqp_variants -- FILE.lp [FILE.lp ...]`
use runtime::miqp::lp_format::read_lp;
use runtime::miqp::{Branching, MiqpSettings, MiqpSolver};

fn main() {
    let mut files: Vec<String> = std::env::args().skip(1).collect();
    // `--mission`: the condensed hybrid MPC's settings (no big-M tightening, no aggregation)
    let mission = files.iter().any(|f| f == "--mission");
    files.retain(|f| f != "--mission");
    // `--only NAME`: that variant alone (e.g. for a profile)
    let only = files.iter().position(|f| f == "--only").map(|i| {
        let name = files.get(i + 1).cloned().unwrap_or_default();
        files.drain(i..(i + 2).min(files.len()));
        name
    });
    let mut base = MiqpSettings {
        time_limit_s: 20.0,
        ..Default::default()
    };
    if mission {
        base.tighten_big_m = Some(false);
        base.presolve_settings.aggregate = None;
    }
    let variants: Vec<(&str, MiqpSettings)> = vec![
        ("default", base.clone()),
        (
            "tightening flip",
            MiqpSettings {
                tighten_big_m: Some(mission),
                ..base.clone()
            },
        ),
        (
            "bound rounds 2",
            MiqpSettings {
                bound_rounds: 2,
                ..base.clone()
            },
        ),
        (
            "bound rounds 0",
            MiqpSettings {
                bound_rounds: 0,
                ..base.clone()
            },
        ),
        (
            "pseudocost",
            MiqpSettings {
                branching: Branching::Pseudocost,
                ..base.clone()
            },
        ),
        (
            "most fractional",
            MiqpSettings {
                branching: Branching::MostFractional,
                ..base.clone()
            },
        ),
        (
            "root only",
            MiqpSettings {
                node_limit: 1,
                ..base.clone()
            },
        ),
        (
            "no presolve",
            MiqpSettings {
                presolve: false,
                ..base.clone()
            },
        ),
        (
            "no rounding",
            MiqpSettings {
                rounding: false,
                ..base.clone()
            },
        ),
        ("no cuts", {
            let mut s = base.clone();
            s.cuts.rounds = 0;
            s
        }),
        ("cuts at once", {
            let mut s = base.clone();
            s.cuts.after_nodes = 0;
            s
        }),
    ];
    for f in &files {
        let text = match std::fs::read_to_string(f) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{f}: {e}");
                continue;
            }
        };
        let p = match read_lp(&text) {
            Ok(lp) => lp.miqp,
            Err(e) => {
                eprintln!("{f}: {e}");
                continue;
            }
        };
        println!("{f}:");
        for (name, s) in &variants {
            if only.as_deref().is_some_and(|o| o != *name) {
                continue;
            }
            match MiqpSolver::new(s.clone()).solve(&p, None) {
                Ok(r) => println!(
                    "  {name:16} {:14} obj {:.9e} bound {:.9e} nodes {:6} qp iters {:7} {:9.2} ms",
                    r.status.as_str(),
                    r.objective,
                    r.best_bound,
                    r.nodes,
                    r.qp_iterations,
                    r.solve_time_s * 1e3
                ),
                Err(e) => println!("  {name:16} error: {e}"),
            }
        }
    }
}
