//! Property: random models of every section kind compile, and `check` finds their MLD equal to
//! their meaning (the evaluator). A failure here is a counterexample in the lowering or in the
//! front end; proptest prints the generated source.

mod common;

use common::render;
use compiler::check::{check, CheckOptions};
use proptest::prelude::*;

const LOGIC: [&str; 5] = [
    "(d1 & ~b) | (d2 -> s)",
    "d1 <-> d2",
    "~(d1 | b) & (s | d2)",
    "(d1 -> d2) & (b <- s)",
    "d1 & d2 & b | ~s",
];

fn coef() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-40i32..=-2).prop_map(|k| k as f64 / 8.0),
        (2i32..=40).prop_map(|k| k as f64 / 8.0)
    ]
}

fn num() -> impl Strategy<Value = f64> {
    (-24i32..=24).prop_map(|k| k as f64 / 8.0)
}

#[allow(clippy::too_many_arguments)]
fn source(
    a: [f64; 3],
    c: [f64; 2],
    k: [f64; 3],
    m: [f64; 2],
    logic: usize,
    strict: bool,
) -> String {
    let rel = if strict { "<" } else { "<=" };
    format!(
        "SYSTEM p {{
  INTERFACE {{
    STATE {{ REAL x1 [-5, 5]; REAL x2 [-5, 5]; BOOL s; }}
    INPUT {{ REAL u [-1, 1]; BOOL b; }}
    OUTPUT {{ REAL y; BOOL o; }}
  }}
  IMPLEMENTATION {{
    AUX {{ BOOL d1, d2, e; REAL z1, z2; }}
    AD {{ d1 = {a0}*x1 + {a1}*u {rel} {c0}; d2 = {a2}*x2 >= {c1}; }}
    LOGIC {{ e = {lg}; }}
    DA {{ z1 = {{ IF e THEN {k0}*x1 + {k1}*u ELSE {k2}*x2 }};
         z2 = {{ IF d2 THEN z1 + 1 ELSE -u }}; }}
    CONTINUOUS {{ x1 = 0.5*x1 + 0.1*z1; x2 = 0.3*x2 + 0.1*z2 + (REAL s); }}
    AUTOMATA {{ s = d1 | b; }}
    MUST {{ x1 + u <= {m0}; d1 -> (x2 <= {m1}); }}
    OUTPUT {{ y = z1 + x2; o = e & s; }}
  }}
}}
",
        a0 = a[0],
        a1 = a[1],
        a2 = a[2],
        c0 = c[0],
        c1 = c[1],
        k0 = k[0],
        k1 = k[1],
        k2 = k[2],
        m0 = m[0] + 2.0,
        m1 = m[1],
        lg = LOGIC[logic],
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn random_models_pass_check(
        a in [coef(), coef(), coef()],
        c in [num(), num()],
        k in [coef(), coef(), coef()],
        m in [num(), num()],
        logic in 0usize..LOGIC.len(),
        strict in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let src = source(a, c, k, m, logic, strict);
        let c = compiler::compile_source(&src, "p.hys", &compiler::Options::default())
            .unwrap_or_else(|e| panic!("{}\n{src}", render(&e, "p.hys", &src)));
        let r = check(&c.model, &c.mld, &CheckOptions { samples: 30, seed, ..Default::default() });
        prop_assert!(r.passed(), "{}\n{}", r.to_text(), src);
    }
}
