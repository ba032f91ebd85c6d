//! Solve LP files with variants of the branch-and-bound settings and print status, objective,
//! nodes and time per file and variant (the objectives must agree; the nodes say which setting
//! helps on which problem).
//!
//! Run: `cargo run --release -p runtime --example miqp_variants -- FILE.lp [FILE.lp ...]`
use runtime::miqp::lp_format::read_lp;
use runtime::miqp::{Branching, MiqpSettings, MiqpSolver};

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    let base = MiqpSettings {
        time_limit_s: 20.0,
        ..Default::default()
    };
    let variants: Vec<(&str, MiqpSettings)> = vec![
        ("default", base.clone()),
        (
            "no tightening",
            MiqpSettings {
                tighten_big_m: Some(false),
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
            "no rounding",
            MiqpSettings {
                rounding: false,
                ..base.clone()
            },
        ),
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
