//! The PWA form of every model in models/, and the PWA form simulated against the MLD on
//! sampled (x, u).

mod common;
mod pwa_util;

use compiler::pwa::{convert, Options, Pwa};
use pwa_util::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// Models with more binaries than this are skipped (with a message): their regions number in
/// the millions (uav_vehicle: 24 Boolean states that any value of may hold).
const MAX_BINARIES: usize = 30;

type Converted = Vec<(String, compiler::Compiled, Pwa)>;

/// Every model converted once, shared by the tests of this file.
fn converted() -> &'static Converted {
    static ALL: std::sync::OnceLock<Converted> = std::sync::OnceLock::new();
    ALL.get_or_init(convert_all)
}

fn convert_all() -> Converted {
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
        let p = convert(&c.mld, &Options::default()).unwrap_or_else(|e| panic!("{stem}: {e}"));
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
    for (stem, _, p) in converted() {
        assert!(!p.regions.is_empty(), "{stem}: no region");
        assert!(
            p.well_posed(),
            "{stem}: {}",
            compiler::pwa::export::to_text(p)
        );
    }
}

/// A point of the bounds of x and u: reals uniform, Booleans 0 or 1.
fn sample(rng: &mut SmallRng, lo: &[f64], hi: &[f64], nreal: usize) -> Vec<f64> {
    (0..lo.len())
        .map(|i| {
            if i >= nreal {
                f64::from(u8::from(rng.random_bool(0.5)))
            } else if hi[i] > lo[i] {
                rng.random_range(lo[i]..=hi[i])
            } else {
                lo[i]
            }
        })
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// At sampled (x, u): a point lies in exactly one region iff the MLD admits some (d, z)
/// there (found by `pwa_util::mld_solutions`, which shares no code with the conversion),
/// and the region's x(k+1), y(k) equal the MLD's at every (d, z) it admits, and the model's
/// own meaning (`compiler::eval`), to 1e-9.
#[test]
fn pwa_form_simulates_like_the_mld() {
    let mut rng = SmallRng::seed_from_u64(7);
    for (stem, c, p) in converted() {
        let m = &c.mld;
        let (mut located, mut outside) = (0, 0);
        for _ in 0..150 {
            let mut x = sample(&mut rng, &m.xl, &m.xu, m.nxr);
            let mut u = sample(&mut rng, &m.ul, &m.uu, m.nur);
            // half of the points take the Boolean entries of a random region (MUST often
            // allows few combinations of Boolean inputs, as one gear of six)
            if rng.random_bool(0.5) {
                let r = &p.regions[rng.random_range(0..p.regions.len())];
                for (b, &v) in p.binaries.iter().zip(&r.mode) {
                    let v = f64::from(u8::from(v));
                    match b.vec {
                        compiler::mld::VecKind::X => x[b.index] = v,
                        compiler::mld::VecKind::U => u[b.index] = v,
                        _ => {}
                    }
                }
            }
            let sols = mld_solutions(m, &x, &u);
            let regs = p.regions_at(&x, &u, 1e-9);
            if sols.is_empty() {
                assert!(
                    regs.is_empty(),
                    "{stem}: {x:?} {u:?} in {regs:?}, MLD infeasible"
                );
                outside += 1;
                continue;
            }
            assert_eq!(regs.len(), 1, "{stem}: x {x:?} u {u:?} in regions {regs:?}");
            located += 1;
            let r = &p.regions[regs[0]];
            let maps = r.maps.as_ref().unwrap();
            let (xn, y, z) = (
                maps.next_state(&x, &u),
                maps.output(&x, &u),
                maps.aux(&x, &u),
            );
            for s in &sols {
                let xm = m.next_state(&x, &u, &s.d, &s.z);
                let ym = m.output(&x, &u, &s.d, &s.z);
                for (a, b) in xn.iter().zip(&xm).chain(y.iter().zip(&ym)) {
                    assert!(
                        close(*a, *b, 1e-9),
                        "{stem}: x {x:?} u {u:?}: PWA {xn:?} {y:?}, MLD {xm:?} {ym:?}"
                    );
                }
                for (a, b) in z.iter().zip(&s.z) {
                    assert!(close(*a, *b, 1e-7), "{stem}: z {z:?} against {:?}", s.z);
                }
            }
            // and the model's own meaning (no free aux in models/)
            if let Some((xe, ye)) = meaning(c, &x, &u) {
                for (a, b) in xn.iter().zip(&xe).chain(y.iter().zip(&ye)) {
                    assert!(
                        close(*a, *b, 1e-9),
                        "{stem}: PWA {xn:?} {y:?}, model {xe:?} {ye:?}"
                    );
                }
            }
            // the region's own d and z satisfy the MLD's rows
            let d = p.d_of(r);
            assert_eq!(m.first_violated(&x, &u, &d, &z, 1e-9), None, "{stem}");
        }
        eprintln!("{stem}: {located} samples in a region, {outside} outside every region (MLD infeasible there)");
        assert!(
            located >= 10,
            "{stem}: only {located} of 150 samples admissible"
        );
    }
}
