//! Presolve LP files and print the reduction: variables, binaries and rows before and after,
//! the presolve statistics and the presolve time (median and minimum over repeated runs).
//!
//! Run: `cargo run --release -p runtime --example miqp_presolve_lp -- FILE.lp [FILE.lp ...]
//! [--repeat K] [--gap G] [--no-aggregate] [--write-dir DIR]` (`--gap` sets
//! `PresolveSettings::indicator_gap`, `--no-aggregate` turns aggregation off as in the condensed
//! hybrid MPC;
//! `--write-dir` writes each reduced problem as an LP file, e.g. for peer solvers whose
//! licence limits the size).
use runtime::miqp::lp_format::read_lp;
use runtime::miqp::presolve::{presolve, PresolveOutcome, PresolveSettings};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut repeat = 200usize;
    let mut write_dir: Option<String> = None;
    let mut gap = 0.0;
    let mut aggregate = true;
    let mut files = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--repeat" {
            repeat = it.next().and_then(|s| s.parse().ok()).expect("--repeat K");
        } else if a == "--write-dir" {
            write_dir = it.next().cloned();
        } else if a == "--no-aggregate" {
            aggregate = false;
        } else if a == "--gap" {
            gap = it.next().and_then(|s| s.parse().ok()).expect("--gap G");
        } else {
            files.push(a.clone());
        }
    }
    let mut s = PresolveSettings {
        indicator_gap: gap,
        ..Default::default()
    };
    if !aggregate {
        s.aggregate = None;
    }
    for f in files {
        let text = std::fs::read_to_string(&f).expect("read LP file");
        let p = read_lp(&text).expect("parse LP file").miqp;
        let mut times = Vec::with_capacity(repeat);
        let mut out = None;
        for _ in 0..repeat.max(1) {
            let t = Instant::now();
            let o = presolve(&p, &s).expect("valid problem");
            times.push(t.elapsed().as_secs_f64() * 1e3);
            out = Some(o);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let med = times[times.len() / 2];
        println!("{f}:");
        println!(
            "  before: {} variables ({} binary), {} rows, {} nonzeros",
            p.n(),
            p.binaries().len(),
            p.m(),
            p.rows.iter().map(|r| r.coeffs.len()).sum::<usize>()
        );
        match out.expect("at least one run") {
            PresolveOutcome::Infeasible { reason } => println!("  infeasible: {reason}"),
            PresolveOutcome::Reduced(r) => {
                let q = &r.problem;
                println!(
                    "  after:  {} variables ({} binary), {} rows, {} nonzeros",
                    q.n(),
                    q.binaries().len(),
                    q.m(),
                    q.rows.iter().map(|r| r.coeffs.len()).sum::<usize>()
                );
                println!("  stats: {:?}", r.stats);
                if let Some(d) = &write_dir {
                    let name = std::path::Path::new(&f)
                        .file_name()
                        .map_or("reduced.lp".into(), |n| n.to_string_lossy().into_owned());
                    std::fs::create_dir_all(d).expect("--write-dir");
                    std::fs::write(format!("{d}/{name}"), runtime::miqp::lp_format::write_lp(q))
                        .expect("write reduced LP");
                }
            }
        }
        println!(
            "  presolve time [ms]: median {med:.3}, min {:.3} over {} runs",
            times[0],
            times.len()
        );
    }
}
