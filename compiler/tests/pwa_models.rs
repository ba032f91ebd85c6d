//! The PWA form of every model in models/, and the PWA form simulated against the MLD on
//! sampled (x, u).

mod pwa_util;

use compiler::pwa::{convert, Options, Pwa};
use pwa_util::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// Models with more binaries than this are skipped (with a message): their regions number in
/// the millions (uav_vehicle: 24 Boolean states that any value of may hold).
const MAX_BINARIES: usize = 30;

fn converted() -> Vec<(String, compiler::Compiled, Pwa)> {
    let mut out = Vec::new();
    for path in model_files() {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let c = compile_file(&path);
        let n = compiler::pwa::binaries_of(&c.mld).len();
        if n > MAX_BINARIES {
            eprintln!("skipped: {stem}: {n} binaries (2^{n} combinations) is more than this suite enumerates");
            continue;
        }
        let t = Instant::now();
        let p = convert(&c.mld, &Options::default())
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        eprintln!(
            "{stem}: {} binaries, {} regions, {} of {} combinations examined ({} empty), {} nodes, {} LPs, {:.2} s",
            n,
            p.regions.len(),
            p.leaves,
            p.combinations(),
            p.empty_leaves,
            p.nodes,
            p.lps,
            t.elapsed().as_secs_f64()
        );
        out.push((stem, c, p));
    }
    out
}

#[test]
fn every_model_converts() {
    for (stem, c, p) in converted() {
        assert!(!p.regions.is_empty(), "{stem}: no region");
        assert!(p.well_posed(), "{stem}: {}", compiler::pwa::export::to_text(&p));
        let _ = c;
    }
}
