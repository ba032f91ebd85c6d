//! The PWA form on small cases with known answers: the two regions of Bemporad and Morari's
//! example, a non-unique z, overlapping regions (d not unique), pruning of the search, limits
//! and bad input.

mod common;
mod pwa_util;

use compiler::mld::{Mat, Mld};
use compiler::pwa::{convert, export, Options, PwaError};
use pwa_util::*;

#[test]
fn bm99_has_its_two_regions() {
    let c = compile_file(&models_dir().join("pwa_bm99.hys"));
    let p = convert(&c.mld, &Options::default()).unwrap();
    assert_eq!(p.regions.len(), 2);
    assert_eq!((p.leaves, p.combinations()), (2, 2.0));
    assert!(p.well_posed());
    let a = std::f64::consts::PI / 3.0;
    for r in &p.regions {
        let d = r.mode[0];
        let s = if d { a.sin() } else { -a.sin() };
        let want = [[0.8 * a.cos(), -0.8 * s], [0.8 * s, 0.8 * a.cos()]];
        let m = r.maps.as_ref().unwrap();
        for (i, row) in want.iter().enumerate() {
            for (j, &w) in row.iter().enumerate() {
                assert!((m.a.get(i, j) - w).abs() < 1e-12, "d = {d}: A = {:?}", m.a);
            }
        }
        assert_eq!(m.b.to_rows(), vec![vec![0.0], vec![1.0]]);
        assert_eq!(m.f, vec![0.0, 0.0]);
        assert_eq!(m.c.to_rows(), vec![vec![0.0, 1.0]]);
        assert_eq!(r.dim, 3);
        // d = 1 on x1 >= 0, d = 0 on x1 <= -eps, both inside the bounds
        assert!(r.contains(&[if d { 0.0 } else { -1e-5 }, 10.0, -1.0], 0.0));
        assert!(!r.contains(&[if d { -1e-5 } else { 0.0 }, 0.0, 0.0], 0.0));
        assert!(!r.contains(&[1.0, 10.5, 0.0], 0.0));
        // the big-M rows of the DA items are gone: the x1 threshold and the box remain
        assert_eq!(r.h.nrows, 6, "{}", export::to_text(&p));
    }
}

#[test]
fn a_free_z_makes_a_region_ill_posed() {
    let c = compile_src(
        "SYSTEM freez { INTERFACE { STATE { REAL x [-1, 1]; } }
         IMPLEMENTATION { AUX { REAL z [-5, 5]; } CONTINUOUS { x = z; } } }",
    );
    let p = convert(&c.mld, &Options::default()).unwrap();
    assert_eq!(p.regions.len(), 1);
    assert!(!p.well_posed());
    let r = &p.regions[0];
    assert!(r.maps.is_none());
    let why = r.problem.as_deref().unwrap();
    assert!(
        why.contains("z(1) `z`") && why.contains("not unique"),
        "{why}"
    );
    let t = export::to_text(&p);
    assert!(
        t.contains("NOT well posed: 1 region with a non-unique z"),
        "{t}"
    );
    let j: serde_json::Value = serde_json::from_str(&export::to_json(&p)).unwrap();
    assert_eq!(j["well_posed"], false);
    assert_eq!(j["regions"][0]["H"], serde_json::Value::Null);
    assert_eq!(
        j["regions"][0]["lifted"]["H"][0].as_array().unwrap().len(),
        2
    );
}

/// x(k+1) = d with nothing tying d to x: both values of d hold everywhere.
fn free_d() -> Mld {
    let mut m = Mld::empty("freed", 1, 0, 0, 1, 0);
    m.nxr = 1;
    m.names.x = vec!["x".into()];
    m.names.d = vec!["d".into()];
    m.xl = vec![-1.0];
    m.xu = vec![1.0];
    m.B2.set(0, 0, 1.0);
    m
}

#[test]
fn overlapping_regions_are_reported() {
    let p = convert(&free_d(), &Options::default()).unwrap();
    assert_eq!(p.regions.len(), 2);
    assert_eq!(p.overlaps, vec![(0, 1)]);
    assert!(!p.well_posed());
    assert!(export::to_text(&p).contains("1 overlapping pair (1, 2)"));
    // tying d to x (d = 1 iff x >= 0, with a gap) separates them
    let mut m = free_d();
    m.ne = 2;
    m.E1 = Mat::zeros(2, 0);
    m.E3 = Mat::zeros(2, 0);
    m.E2 = Mat::from_rows(&[vec![1.0], vec![-1.0]], 1);
    m.E4 = Mat::from_rows(&[vec![1.0], vec![-1.0]], 1);
    m.E5 = vec![0.0, 0.5];
    m.rows = vec![c_row(); 2];
    let p = convert(&m, &Options::default()).unwrap();
    assert!(p.overlaps.is_empty(), "{}", export::to_text(&p));
    assert_eq!(p.regions.len(), 2);
}

fn c_row() -> compiler::mld::RowSource {
    compiler::mld::RowSource {
        section: dsl::ast::SectionKind::Must,
        line: 1,
        text: "test".into(),
        part: String::new(),
        equality: false,
        item: None,
        span: dsl::ast::Span { start: 0, end: 0 },
    }
}

/// Twelve thresholds on one state: 13 regions of 4096 combinations.
const LADDER: &str = "SYSTEM ladder {
  INTERFACE { STATE { REAL x [0, 13]; } PARAMETER { REAL N = 12; } }
  IMPLEMENTATION {
    AUX { BOOL d(N); REAL z(N); }
    AD { FOR (i = 1:N) { d(i) = x >= i; } }
    DA { FOR (i = 1:N) { z(i) = { IF d(i) THEN 1 ELSE 0 }; } }
    CONTINUOUS { x = 0.5*x + SUM(z(1:N)); }
  }
}";

#[test]
fn the_search_prunes_infeasible_combinations() {
    let c = compile_src(LADDER);
    let p = convert(&c.mld, &Options::default()).unwrap();
    assert_eq!(p.regions.len(), 13);
    assert_eq!(p.combinations(), 4096.0);
    assert!(p.leaves <= 13, "{} leaves examined", p.leaves);
    assert!(p.nodes < 200, "{} nodes", p.nodes);
    assert!(p.well_posed());
    // on region k (k thresholds passed) x+ = 0.5 x + k
    for r in &p.regions {
        let k = r.mode.iter().filter(|v| **v).count() as f64;
        let m = r.maps.as_ref().unwrap();
        assert_eq!((m.a.get(0, 0), m.f[0]), (0.5, k));
    }
}

#[test]
fn limits_and_bad_input_are_errors() {
    let c = compile_src(LADDER);
    let o = Options {
        max_regions: 5,
        ..Options::default()
    };
    let e = convert(&c.mld, &o).unwrap_err();
    assert!(
        matches!(e, PwaError::TooManyRegions { limit: 5, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("--max-regions"));
    let o = Options {
        max_nodes: 10,
        ..Options::default()
    };
    assert!(matches!(
        convert(&c.mld, &o),
        Err(PwaError::TooManyNodes { limit: 10, .. })
    ));
    let mut bad = c.mld.clone();
    bad.E5.pop();
    assert!(matches!(
        convert(&bad, &Options::default()),
        Err(PwaError::BadMld(_))
    ));
}

#[test]
fn a_model_whose_must_excludes_everything_has_no_region() {
    let c = compile_src(
        "SYSTEM none { INTERFACE { STATE { REAL x [0, 1]; } INPUT { REAL u [0, 1]; } }
         IMPLEMENTATION { CONTINUOUS { x = u; } MUST { x + u >= 3; } } }",
    );
    let p = convert(&c.mld, &Options::default()).unwrap();
    assert!(p.regions.is_empty());
    assert_eq!(p.leaves, 1);
    assert_eq!(p.empty_leaves, 1);
}
