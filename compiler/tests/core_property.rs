//! Property: for random small well-posed models, at every sampled admissible (x, u) the MLD's
//! solution set is exactly the definitions' (d, z) when MUST holds and empty when it does not,
//! and x(k+1), y(k) agree with the definitions. The definitions are evaluated here, straight
//! from the IR (independently of `compiler::eval`); every d in {0,1}^nd is enumerated and z is
//! pinned down by LP (clarabel) for the d that pass the z-free rows.

mod common;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
};
use common::*;
use compiler::ir::{Affine, BoolExpr, ItemKind, Model, Rel, VarId, VarKind as K, VarType};
use compiler::lower::{build_mld, LowerOptions};
use compiler::mld::{Mld, VecKind};
use compiler::tighten::lower_tightened;
use dsl::ast::SectionKind as S;
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const GAP: f64 = 0.02;

struct Gen {
    rng: SmallRng,
    reals: Vec<VarId>,
    bools: Vec<VarId>,
}

impl Gen {
    fn affine(&mut self, with_bools: bool) -> Affine {
        let mut terms = Vec::new();
        let n = self.rng.random_range(1..=3);
        for _ in 0..n {
            let v = self.reals[self.rng.random_range(0..self.reals.len())];
            terms.push((v, (self.rng.random_range(-20..=20) as f64) / 4.0));
        }
        if with_bools && self.rng.random_bool(0.3) {
            let v = self.bools[self.rng.random_range(0..self.bools.len())];
            terms.push((v, self.rng.random_range(-4..=4) as f64));
        }
        aff(&terms, self.rng.random_range(-8..=8) as f64 / 2.0)
    }
    fn boolexpr(&mut self, depth: u32) -> BoolExpr {
        let leaf = depth == 0 || self.rng.random_bool(0.3);
        if leaf {
            return match self.rng.random_range(0..10) {
                0 => BoolExpr::Cmp(
                    self.affine(false),
                    [Rel::Le, Rel::Ge, Rel::Lt, Rel::Gt][self.rng.random_range(0..4)],
                ),
                1 if self.rng.random_bool(0.2) => BoolExpr::Const(self.rng.random_bool(0.5)),
                _ => BoolExpr::Var(self.bools[self.rng.random_range(0..self.bools.len())]),
            };
        }
        match self.rng.random_range(0..6) {
            0 => BoolExpr::Not(Box::new(self.boolexpr(depth - 1))),
            1 => BoolExpr::And(vec![self.boolexpr(depth - 1), self.boolexpr(depth - 1)]),
            2 => BoolExpr::Or(vec![
                self.boolexpr(depth - 1),
                self.boolexpr(depth - 1),
                self.boolexpr(depth - 1),
            ]),
            3 => BoolExpr::Implies(
                Box::new(self.boolexpr(depth - 1)),
                Box::new(self.boolexpr(depth - 1)),
            ),
            4 => BoolExpr::Iff(
                Box::new(self.boolexpr(depth - 1)),
                Box::new(self.boolexpr(depth - 1)),
            ),
            _ => BoolExpr::Var(self.bools[self.rng.random_range(0..self.bools.len())]),
        }
    }
}

/// A random acyclic model: definitions only use earlier definitions, all quantities bounded.
fn random_model(seed: u64) -> Model {
    let mut b = Builder::new("rand");
    let mut g = Gen {
        rng: SmallRng::seed_from_u64(seed),
        reals: Vec::new(),
        bools: Vec::new(),
    };
    let x1 = b.real("x1", K::State, -5.0, 5.0);
    let x2 = b.real("x2", K::State, -3.0, 4.0);
    let xb = b.boolean("xb", K::State);
    let u = b.real("u", K::Input, -2.0, 2.0);
    let ub = b.boolean("ub", K::Input);
    g.reals = vec![x1, x2, u];
    g.bools = vec![xb, ub];
    let naux = g.rng.random_range(2..=5);
    for k in 0..naux {
        if g.rng.random_bool(0.5) {
            let d = b.boolean(&format!("d{k}"), K::Aux);
            if g.rng.random_bool(0.6) {
                let h = g.affine(true);
                b.item(
                    S::Ad,
                    &format!("d{k} = ..."),
                    ItemKind::Ad { d, h, given: None },
                );
            } else {
                let expr = g.boolexpr(3);
                b.item(
                    S::Logic,
                    &format!("d{k} = ..."),
                    ItemKind::Logic { d, expr },
                );
            }
            g.bools.push(d);
        } else {
            let z = b.free(&format!("z{k}"), K::Aux);
            if g.rng.random_bool(0.4) {
                let f = g.affine(true);
                b.item(S::Linear, &format!("z{k} = ..."), ItemKind::Linear { z, f });
            } else {
                let cond = g.boolexpr(2);
                let then = g.affine(true);
                let otherwise = if g.rng.random_bool(0.3) {
                    Affine::default()
                } else {
                    g.affine(true)
                };
                b.item(
                    S::Da,
                    &format!("z{k} = IF ..."),
                    ItemKind::Da {
                        z,
                        cond,
                        then,
                        then_given: None,
                        otherwise,
                        else_given: None,
                    },
                );
            }
            g.reals.push(z);
        }
    }
    for _ in 0..g.rng.random_range(0..=2) {
        if g.rng.random_bool(0.5) {
            let mut f = g.affine(true);
            f.constant -= 6.0; // usually but not always satisfied
            b.item(S::Must, "f <= 0", ItemKind::MustAffine { f, rel: Rel::Le });
        } else {
            let expr = g.boolexpr(2);
            b.item(S::Must, "logic", ItemKind::MustLogic { expr });
        }
    }
    let f1 = g.affine(true);
    b.item(
        S::Continuous,
        "x1 = ...",
        ItemKind::Continuous { x: x1, f: f1 },
    );
    let e = g.boolexpr(2);
    b.item(
        S::Automata,
        "xb = ...",
        ItemKind::Automata { x: xb, expr: e },
    );
    let y = b.free("y", K::Output);
    let yb = b.boolean("yb", K::Output);
    let fy = g.affine(true);
    b.item(S::Output, "y = ...", ItemKind::OutputReal { y, f: fy });
    let ey = g.boolexpr(2);
    b.item(
        S::Output,
        "yb = ...",
        ItemKind::OutputBool { y: yb, expr: ey },
    );
    b.m
}

/// The definitions' meaning: values of every variable, MUST, the next state and outputs,
/// and the smallest distance of any comparison to its threshold.
struct Meaning {
    vals: Vec<f64>,
    must: bool,
    next: Vec<(VarId, f64)>,
    out: Vec<(VarId, f64)>,
    margin: f64,
}

fn eval_bool(e: &BoolExpr, vals: &[f64], margin: &mut f64) -> bool {
    match e {
        BoolExpr::Const(b) => *b,
        BoolExpr::Var(v) => vals[*v] > 0.5,
        BoolExpr::Not(a) => !eval_bool(a, vals, margin),
        BoolExpr::And(v) => v
            .iter()
            .map(|c| eval_bool(c, vals, margin))
            .fold(true, |a, b| a & b),
        BoolExpr::Or(v) => v
            .iter()
            .map(|c| eval_bool(c, vals, margin))
            .fold(false, |a, b| a | b),
        BoolExpr::Implies(a, b) => {
            let a = eval_bool(a, vals, margin);
            let b = eval_bool(b, vals, margin);
            !a | b
        }
        BoolExpr::Iff(a, b) => {
            let a = eval_bool(a, vals, margin);
            let b = eval_bool(b, vals, margin);
            a == b
        }
        BoolExpr::Cmp(f, rel) => {
            let v = f.eval(vals);
            *margin = margin.min(v.abs());
            match rel {
                Rel::Le => v <= 0.0,
                Rel::Ge => v >= 0.0,
                Rel::Lt => v < 0.0,
                Rel::Gt => v > 0.0,
                Rel::Eq => v == 0.0,
            }
        }
    }
}

fn meaning(m: &Model, base: &[f64]) -> Meaning {
    let mut vals = base.to_vec();
    let mut margin = f64::INFINITY;
    let mut must = true;
    let mut next = Vec::new();
    let mut out = Vec::new();
    for it in &m.items {
        match &it.kind {
            ItemKind::Ad { d, h, .. } => {
                let v = h.eval(&vals);
                margin = margin.min(v.abs());
                vals[*d] = (v <= 0.0) as u8 as f64;
            }
            ItemKind::Logic { d, expr } => {
                vals[*d] = eval_bool(expr, &vals, &mut margin) as u8 as f64;
            }
            ItemKind::Linear { z, f } => vals[*z] = f.eval(&vals),
            ItemKind::Da {
                z,
                cond,
                then,
                otherwise,
                ..
            } => {
                let c = eval_bool(cond, &vals, &mut margin);
                vals[*z] = if c {
                    then.eval(&vals)
                } else {
                    otherwise.eval(&vals)
                };
            }
            ItemKind::MustAffine { f, .. } => {
                let v = f.eval(&vals);
                margin = margin.min(v.abs());
                must &= v <= 0.0;
            }
            ItemKind::MustLogic { expr } => must &= eval_bool(expr, &vals, &mut margin),
            ItemKind::Continuous { x, f } => next.push((*x, f.eval(&vals))),
            ItemKind::Automata { x, expr } => {
                next.push((*x, eval_bool(expr, &vals, &mut margin) as u8 as f64))
            }
            ItemKind::OutputReal { y, f } => out.push((*y, f.eval(&vals))),
            ItemKind::OutputBool { y, expr } => {
                out.push((*y, eval_bool(expr, &vals, &mut margin) as u8 as f64))
            }
        }
    }
    Meaning {
        vals,
        must,
        next,
        out,
        margin,
    }
}

/// `min c'z` s.t. `rows z <= b`: Some(value) if solved, None if infeasible, Err if unbounded
/// or the solver failed.
fn lp(nz: usize, rows: &[(Vec<f64>, f64)], c: &[f64]) -> Result<Option<f64>, String> {
    let m = rows.len();
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..nz {
        for (i, (r, _)) in rows.iter().enumerate() {
            if r[j] != 0.0 {
                rowval.push(i);
                nzval.push(r[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, nz, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let p = CscMatrix::zeros((nz, nz));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let cones = [NonnegativeConeT(m)];
    let mut s =
        DefaultSolver::new(&p, c, &a, &b, &cones, settings).map_err(|e| format!("{e:?}"))?;
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok(Some(c.iter().zip(&s.solution.x).map(|(a, b)| a * b).sum()))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        st => Err(format!("LP status {st:?}")),
    }
}

/// A feasible d with the range of each z.
type Feasible = (Vec<f64>, Vec<(f64, f64)>);

fn mld_vectors(mld: &Mld, vals: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; mld.nx];
    let mut u = vec![0.0; mld.nu];
    for (v, s) in mld.var_slots.iter().enumerate() {
        match s.vec {
            VecKind::X => x[s.index] = vals[v],
            VecKind::U => u[s.index] = vals[v],
            _ => {}
        }
    }
    (x, u)
}

fn check_model(seed: u64, tighten: bool) -> Result<usize, String> {
    let model = random_model(seed);
    let opts = LowerOptions::default();
    let built = if tighten {
        lower_tightened(&model, &opts).map(|(out, _)| out)
    } else {
        build_mld(&model, &opts)
    };
    let out = match built {
        Ok(o) => o,
        // a random MUST can be a contradiction (rejected by truth table): nothing to sample
        Err(e) if e.iter().any(|d| d.message.contains("always false")) => return Ok(0),
        Err(e) => {
            let msgs: Vec<&String> = e.iter().map(|d| &d.message).collect();
            return Err(format!("lowering failed: {msgs:?}"));
        }
    };
    let mld = &out.mld;
    if mld.nd > 12 {
        return Ok(0); // too many binaries to enumerate in a debug test
    }
    let mut rng = SmallRng::seed_from_u64(seed ^ 0x9e37_79b9);
    let mut checked = 0;
    let z_rows: Vec<usize> = (0..mld.ne)
        .filter(|&r| (0..mld.nz).any(|j| mld.E3.get(r, j) != 0.0))
        .collect();
    let pure_rows: Vec<usize> = (0..mld.ne).filter(|r| !z_rows.contains(r)).collect();
    for _ in 0..60 {
        if checked >= 12 {
            break;
        }
        let mut base = vec![0.0; model.vars.len()];
        for (v, var) in model.vars.iter().enumerate() {
            if var.kind == K::State || var.kind == K::Input {
                base[v] = if var.ty == VarType::Bool {
                    rng.random_range(0..2) as f64
                } else {
                    rng.random_range(var.lo..=var.hi)
                };
            }
        }
        let mean = meaning(&model, &base);
        if mean.margin < GAP {
            continue; // too close to a threshold for the epsilon of strict comparisons
        }
        checked += 1;
        let (x, u) = mld_vectors(mld, &base);
        // rhs per row for this (x, u): E1 u + E4 x + E5
        let mut rhs = mld.E5.clone();
        mld.E1.mul_add(&u, &mut rhs);
        mld.E4.mul_add(&x, &mut rhs);
        // (d, range of each z) for every feasible d
        let mut feasible: Vec<Feasible> = Vec::new();
        for mask in 0u32..(1 << mld.nd) {
            let d: Vec<f64> = (0..mld.nd).map(|i| (mask >> i & 1) as f64).collect();
            let ok = pure_rows.iter().all(|&r| {
                let lhs: f64 = (0..mld.nd).map(|j| mld.E2.get(r, j) * d[j]).sum();
                lhs <= rhs[r] + 1e-9
            });
            if !ok {
                continue;
            }
            if mld.nz == 0 {
                feasible.push((d, Vec::new()));
                continue;
            }
            let rows: Vec<(Vec<f64>, f64)> = z_rows
                .iter()
                .map(|&r| {
                    let lhs: f64 = (0..mld.nd).map(|j| mld.E2.get(r, j) * d[j]).sum();
                    (mld.E3.row(r).to_vec(), rhs[r] - lhs)
                })
                .collect();
            let zero = vec![0.0; mld.nz];
            if lp(mld.nz, &rows, &zero)?.is_none() {
                continue;
            }
            let mut ranges = Vec::new();
            for j in 0..mld.nz {
                let mut c = zero.clone();
                c[j] = 1.0;
                let lo = lp(mld.nz, &rows, &c)?.ok_or("min infeasible")?;
                c[j] = -1.0;
                let hi = -lp(mld.nz, &rows, &c)?.ok_or("max infeasible")?;
                ranges.push((lo, hi));
            }
            feasible.push((d, ranges));
        }
        if !mean.must {
            if !feasible.is_empty() {
                return Err(format!(
                    "MUST fails at {base:?} but the MLD admits {feasible:?}"
                ));
            }
            continue;
        }
        if feasible.len() != 1 {
            return Err(format!(
                "{} feasible d at {base:?} (expected 1): {feasible:?}",
                feasible.len()
            ));
        }
        let (d, zr) = &feasible[0];
        let mut zval = vec![0.0; mld.nz];
        for (v, s) in mld.var_slots.iter().enumerate() {
            match s.vec {
                VecKind::D if d[s.index] != mean.vals[v] => {
                    return Err(format!("d `{}` differs at {base:?}", model.vars[v].name));
                }
                VecKind::Z => {
                    let (lo, hi) = zr[s.index];
                    let t = mean.vals[v];
                    let tol = 1e-6 * (1.0 + t.abs());
                    if (lo - t).abs() > tol || (hi - t).abs() > tol {
                        return Err(format!(
                            "z `{}` range [{lo}, {hi}] but definition {t} at {base:?}",
                            model.vars[v].name
                        ));
                    }
                    zval[s.index] = t;
                }
                _ => {}
            }
        }
        let xn = mld.next_state(&x, &u, d, &zval);
        for &(v, want) in &mean.next {
            let got = xn[mld.var_slots[v].index];
            if (got - want).abs() > 1e-9 * (1.0 + want.abs()) {
                return Err(format!(
                    "x(k+1) of `{}`: {got} vs {want}",
                    model.vars[v].name
                ));
            }
        }
        let y = mld.output(&x, &u, d, &zval);
        for &(v, want) in &mean.out {
            let got = y[mld.var_slots[v].index];
            if (got - want).abs() > 1e-9 * (1.0 + want.abs()) {
                return Err(format!("y of `{}`: {got} vs {want}", model.vars[v].name));
            }
        }
    }
    Ok(checked)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]
    #[test]
    fn mld_solution_set_matches_definitions(seed in any::<u64>()) {
        let r = check_model(seed, false);
        prop_assert!(r.is_ok(), "seed {seed}: {}", r.err().unwrap_or_default());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    /// LP-tightened big-Ms keep the same solution sets.
    #[test]
    fn tightened_mld_solution_set_matches_definitions(seed in any::<u64>()) {
        let r = check_model(seed, true);
        prop_assert!(r.is_ok(), "seed {seed}: {}", r.err().unwrap_or_default());
    }
}

#[test]
fn enough_points_are_checked() {
    // The property above is not vacuous: most seeds give checked points.
    let total: usize = (0..20u64).map(|s| check_model(s, false).unwrap_or(0)).sum();
    assert!(total >= 100, "only {total} points checked");
}
