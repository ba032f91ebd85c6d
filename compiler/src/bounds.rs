//! Bounds by interval arithmetic, in dependency order, and the cycle analysis of definitions.
//!
//! Leaves: declared bounds of states and inputs (a Boolean is `[0, 1]`). A REAL aux with declared
//! bounds uses them (HYSDEL 2; where they cut the derived range we warn "bound not tight"); one
//! without takes the range of its LINEAR definition `z = f`, or the hull of its DA branches
//! (given `[min, max]` lists override the computed ranges). A state's own update never gives it
//! bounds. A bound that would have to be computed through a cycle of definitions is an error
//! naming the chain, raised only where the bound is needed (a big-M); an AUX never defined has
//! its declared bounds or none.

use crate::ir::{Affine, ItemKind, Model, VarId, VarKind, VarType};
use dsl::diagnostic::Diagnostic;

/// A closed interval `[lo, hi]` (either end may be infinite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }
    /// `(-inf, inf)`.
    pub fn unbounded() -> Self {
        Interval::new(f64::NEG_INFINITY, f64::INFINITY)
    }
    /// `[0, 1]`, the range of a binary.
    pub fn binary() -> Self {
        Interval::new(0.0, 1.0)
    }
    /// Both ends finite.
    pub fn is_finite(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
    /// The smallest interval holding both.
    pub fn hull(self, o: Interval) -> Interval {
        Interval::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }
}

/// Why a bound that is needed cannot be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum BoundProblem {
    /// `var` has no finite bound on the needed side; `trace` is the chain of definitions from
    /// the variable used to the one without a bound (`[z, x]`: z is unbounded because x is).
    Unbounded {
        /// The variable in the expression.
        var: VarId,
        /// Chain of variables down to the root cause (starts with `var`).
        trace: Vec<VarId>,
        /// Whether the upper side (true) or the lower side (false) is missing.
        upper: bool,
    },
    /// The bound of `var` would have to be computed through the cycle `chain`.
    Cycle {
        /// The variable in the expression.
        var: VarId,
        /// The cycle, first element repeated at the end (`z1 -> z2 -> z1`).
        chain: Vec<VarId>,
    },
}

/// How a REAL aux gets its range.
#[derive(Debug, Clone)]
enum Def {
    Linear(Affine),
    Da {
        then: Affine,
        then_given: Option<(f64, f64)>,
        otherwise: Affine,
        else_given: Option<(f64, f64)>,
    },
}

#[derive(Debug, Clone, PartialEq)]
enum State {
    Todo,
    Visiting,
    Done(Result<Interval, Vec<VarId>>),
}

/// The bounds of every variable of a model, computed on demand in dependency order.
#[derive(Debug, Clone)]
pub struct Bounds {
    /// Declared or fixed ranges (states, inputs, Booleans, declared aux); `None`: derived.
    leaf: Vec<Option<Interval>>,
    defs: Vec<Option<(usize, Def)>>,
    state: Vec<State>,
    stack: Vec<VarId>,
    /// The item index defining each variable, if any (for messages).
    pub defined_by: Vec<Option<usize>>,
}

fn given(b: &Option<crate::ir::BoundsOverride>) -> Option<(f64, f64)> {
    b.map(|g| (g.min.min(g.max), g.min.max(g.max)))
}

impl Bounds {
    /// Prepare the bounds of `model` (nothing is derived until asked).
    pub fn new(model: &Model) -> Self {
        let n = model.vars.len();
        let mut defs: Vec<Option<(usize, Def)>> = vec![None; n];
        let mut defined_by = vec![None; n];
        for (i, item) in model.items.iter().enumerate() {
            let (v, def) = match &item.kind {
                ItemKind::Linear { z, f } => (*z, Some(Def::Linear(f.clone()))),
                ItemKind::Da {
                    z,
                    then,
                    then_given,
                    otherwise,
                    else_given,
                    ..
                } => (
                    *z,
                    Some(Def::Da {
                        then: then.clone(),
                        then_given: given(then_given),
                        otherwise: otherwise.clone(),
                        else_given: given(else_given),
                    }),
                ),
                ItemKind::Ad { d, .. } | ItemKind::Logic { d, .. } => (*d, None),
                ItemKind::OutputReal { y, f } => (*y, Some(Def::Linear(f.clone()))),
                ItemKind::Continuous { x, .. } | ItemKind::Automata { x, .. } => (*x, None),
                ItemKind::OutputBool { y, .. } => (*y, None),
                ItemKind::MustAffine { .. } | ItemKind::MustLogic { .. } => continue,
            };
            if v < n && defined_by[v].is_none() {
                defined_by[v] = Some(i);
                if model.vars[v].ty == VarType::Real
                    && matches!(model.vars[v].kind, VarKind::Aux | VarKind::Output)
                {
                    defs[v] = def.map(|d| (i, d));
                }
            }
        }
        let leaf = model
            .vars
            .iter()
            .enumerate()
            .map(|(v, var)| {
                if var.ty == VarType::Bool {
                    Some(Interval::binary())
                } else if var.declared_bounds || defs[v].is_none() {
                    Some(Interval::new(var.lo, var.hi))
                } else {
                    None
                }
            })
            .collect();
        Bounds {
            leaf,
            defs,
            state: vec![State::Todo; n],
            stack: Vec::new(),
            defined_by,
        }
    }

    /// Number of model variables covered (ids beyond are binaries added by the compiler).
    pub fn len(&self) -> usize {
        self.leaf.len()
    }

    /// Whether the model has no variables.
    pub fn is_empty(&self) -> bool {
        self.leaf.is_empty()
    }

    /// The range of variable `v` as used in big-Ms: `Err(chain)` if it would have to be
    /// computed through a cycle. Ids at or beyond [`Bounds::len`] are added binaries.
    pub fn var(&mut self, v: VarId) -> Result<Interval, Vec<VarId>> {
        if v >= self.leaf.len() {
            return Ok(Interval::binary());
        }
        if let Some(b) = self.leaf[v] {
            return Ok(b);
        }
        match &self.state[v] {
            State::Done(r) => return r.clone(),
            State::Visiting => {
                let pos = self.stack.iter().position(|&s| s == v).unwrap_or(0);
                let mut chain: Vec<VarId> = self.stack[pos..].to_vec();
                chain.push(v);
                return Err(chain);
            }
            State::Todo => {}
        }
        self.state[v] = State::Visiting;
        self.stack.push(v);
        let r = self.derived(v);
        self.stack.pop();
        let r = match r {
            Some(r) => r,
            None => Ok(Interval::unbounded()),
        };
        // Every member of a cycle is marked with the same chain.
        self.state[v] = State::Done(r.clone());
        r
    }

    /// The range given by the definition of `v` (ignoring declared bounds), if it has one.
    fn derived(&mut self, v: VarId) -> Option<Result<Interval, Vec<VarId>>> {
        let def = self.defs.get(v)?.as_ref()?.1.clone();
        Some(match def {
            Def::Linear(f) => self.affine_raw(&f),
            Def::Da {
                then,
                then_given,
                otherwise,
                else_given,
            } => {
                let a = match then_given {
                    Some((lo, hi)) => Ok(Interval::new(lo, hi)),
                    None => self.affine_raw(&then),
                };
                let b = match else_given {
                    Some((lo, hi)) => Ok(Interval::new(lo, hi)),
                    None => self.affine_raw(&otherwise),
                };
                match (a, b) {
                    (Ok(a), Ok(b)) => Ok(a.hull(b)),
                    (Err(c), _) | (_, Err(c)) => Err(c),
                }
            }
        })
    }

    /// The range given by the definition of a variable with declared bounds, for the "bound
    /// not tight" warning: `None` if it has no definition or the derivation meets a cycle.
    pub fn derived_range(&mut self, v: VarId) -> Option<Interval> {
        if v >= self.leaf.len() || self.defs[v].is_none() {
            return None;
        }
        self.stack.push(v);
        let r = self.derived(v);
        self.stack.pop();
        r.and_then(|r| r.ok())
    }

    fn affine_raw(&mut self, f: &Affine) -> Result<Interval, Vec<VarId>> {
        let mut out = Interval::new(f.constant, f.constant);
        for &(v, c) in &f.terms {
            let b = self.var(v)?;
            let (lo, hi) = if c >= 0.0 {
                (c * b.lo, c * b.hi)
            } else {
                (c * b.hi, c * b.lo)
            };
            out.lo += lo;
            out.hi += hi;
        }
        Ok(out)
    }

    /// The range of `f` for a big-M, or the reason it cannot be computed (a variable without
    /// a bound, a cycle). Finite bounds whose products or sum overflow give an infinite range
    /// (the lowering reports that as an overflow).
    pub fn affine(&mut self, f: &Affine) -> Result<Interval, BoundProblem> {
        let mut out = Interval::new(f.constant, f.constant);
        for &(v, c) in &f.terms {
            let b = match self.var(v) {
                Ok(b) => b,
                Err(chain) => return Err(BoundProblem::Cycle { var: v, chain }),
            };
            let (lo, hi) = if c >= 0.0 {
                (c * b.lo, c * b.hi)
            } else {
                (c * b.hi, c * b.lo)
            };
            if (!hi.is_finite() || !lo.is_finite()) && !b.is_finite() {
                // Report the side of the variable that is missing (upper first). (Finite
                // bounds whose product overflows give an infinite range, for the caller.)
                let upper = !b.hi.is_finite();
                let trace = self.trace(v, upper);
                return Err(BoundProblem::Unbounded {
                    var: v,
                    trace,
                    upper,
                });
            }
            out.lo += lo;
            out.hi += hi;
        }
        Ok(out)
    }

    /// Follow definitions from `v` (missing its `upper` side) to a variable without a bound.
    fn trace(&mut self, v: VarId, upper: bool) -> Vec<VarId> {
        let mut out = vec![v];
        let mut cur = v;
        let mut side = upper;
        while out.len() < 64 {
            if cur >= self.leaf.len() || self.leaf[cur].is_some() {
                break;
            }
            let Some((_, def)) = self.defs[cur].clone() else {
                break;
            };
            let forms: Vec<Affine> = match def {
                Def::Linear(f) => vec![f],
                Def::Da {
                    then,
                    then_given,
                    otherwise,
                    else_given,
                } => {
                    let mut v = Vec::new();
                    if then_given.is_none() {
                        v.push(then);
                    }
                    if else_given.is_none() {
                        v.push(otherwise);
                    }
                    v
                }
            };
            let mut next = None;
            'f: for f in &forms {
                for &(w, c) in &f.terms {
                    let want_upper = if c >= 0.0 { side } else { !side };
                    if let Ok(b) = self.var(w) {
                        let end = if want_upper { b.hi } else { b.lo };
                        if !end.is_finite() {
                            next = Some((w, want_upper));
                            break 'f;
                        }
                    }
                }
            }
            match next {
                Some((w, s)) if !out.contains(&w) => {
                    out.push(w);
                    cur = w;
                    side = s;
                }
                _ => break,
            }
        }
        out
    }
}

/// Result of the cycle analysis of definitions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cycles {
    /// Items whose definition reads the variable they define: `(item, var)`.
    pub self_reference: Vec<(usize, VarId)>,
    /// Cycles of two or more defined variables (each as a chain, first repeated at the end).
    pub chains: Vec<Vec<VarId>>,
}

/// Find cycles among the LINEAR, LOGIC, DA and AD definitions (right-hand sides read at time k
/// in CONTINUOUS, AUTOMATA and OUTPUT never close a cycle).
pub fn definition_cycles(model: &Model) -> Cycles {
    let n = model.vars.len();
    let mut adj: Vec<Vec<VarId>> = vec![Vec::new(); n];
    let mut out = Cycles::default();
    let mut defined = vec![false; n];
    for (i, item) in model.items.iter().enumerate() {
        let (v, reads) = match &item.kind {
            ItemKind::Ad { d, h, .. } => (*d, affine_vars(h)),
            ItemKind::Linear { z, f } => (*z, affine_vars(f)),
            ItemKind::Logic { d, expr } => (*d, bool_vars(expr)),
            ItemKind::Da {
                z,
                cond,
                then,
                otherwise,
                ..
            } => {
                let mut r = bool_vars(cond);
                r.extend(affine_vars(then));
                r.extend(affine_vars(otherwise));
                (*z, r)
            }
            _ => continue,
        };
        if v >= n || defined[v] {
            continue;
        }
        defined[v] = true;
        let mut reads: Vec<VarId> = reads
            .into_iter()
            .filter(|&w| w < n && model.vars[w].kind == VarKind::Aux)
            .collect();
        reads.sort_unstable();
        reads.dedup();
        if reads.contains(&v) {
            out.self_reference.push((i, v));
            reads.retain(|&w| w != v);
        }
        adj[v] = reads;
    }
    // Tarjan's strongly connected components, iteratively.
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut next_index = 0;
    for root in 0..n {
        if index[root] != usize::MAX || adj[root].is_empty() {
            continue;
        }
        let mut call: Vec<(VarId, usize)> = vec![(root, 0)];
        index[root] = next_index;
        low[root] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut k)) = call.last_mut() {
            if *k < adj[v].len() {
                let w = adj[v][*k];
                *k += 1;
                if index[w] == usize::MAX {
                    index[w] = next_index;
                    low[w] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(p, _)) = call.last() {
                    low[p] = low[p].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    if comp.len() > 1 {
                        out.chains.push(cycle_through(&adj, &comp));
                    }
                }
            }
        }
    }
    out.chains.sort();
    out
}

/// A cycle through the smallest member of a strongly connected component.
fn cycle_through(adj: &[Vec<VarId>], comp: &[VarId]) -> Vec<VarId> {
    let start = *comp.iter().min().unwrap_or(&0);
    let inside = |w: VarId| comp.contains(&w);
    // Breadth-first search from start back to start inside the component.
    let mut prev: std::collections::HashMap<VarId, VarId> = std::collections::HashMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for &w in &adj[v] {
            if !inside(w) {
                continue;
            }
            if w == start {
                let mut fwd = vec![start];
                let mut path = Vec::new();
                let mut c = v;
                while c != start {
                    path.push(c);
                    c = prev.get(&c).copied().unwrap_or(start);
                }
                path.reverse();
                fwd.extend(path);
                fwd.push(start);
                return fwd;
            }
            if let std::collections::hash_map::Entry::Vacant(e) = prev.entry(w) {
                e.insert(v);
                queue.push_back(w);
            }
        }
    }
    let mut c = comp.to_vec();
    c.sort_unstable();
    c.push(c[0]);
    c
}

/// The variables in an affine form.
pub fn affine_vars(f: &Affine) -> Vec<VarId> {
    f.terms.iter().map(|t| t.0).collect()
}

/// The variables in a Boolean expression (including those inside comparisons).
pub fn bool_vars(e: &crate::ir::BoolExpr) -> Vec<VarId> {
    use crate::ir::BoolExpr as B;
    let mut out = Vec::new();
    let mut todo = vec![e];
    while let Some(e) = todo.pop() {
        match e {
            B::Const(_) => {}
            B::Var(v) => out.push(*v),
            B::Not(a) => todo.push(a),
            B::And(v) | B::Or(v) => todo.extend(v.iter()),
            B::Implies(a, b) | B::Iff(a, b) => {
                todo.push(a);
                todo.push(b);
            }
            B::Cmp(f, _) => out.extend(affine_vars(f)),
        }
    }
    out
}

/// Format a chain of variables as `a -> b -> a`.
pub fn chain_text(model: &Model, chain: &[VarId]) -> String {
    chain
        .iter()
        .map(|&v| {
            model
                .vars
                .get(v)
                .map(|x| x.name.clone())
                .unwrap_or_else(|| format!("#{v}"))
        })
        .collect::<Vec<_>>()
        .join(" -> ")
}

/// "bound not tight" warnings: declared bounds of a REAL aux that cut its derived range.
pub fn not_tight_warnings(model: &Model, b: &mut Bounds) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for (v, var) in model.vars.iter().enumerate() {
        if var.ty != VarType::Real || var.kind != VarKind::Aux || !var.declared_bounds {
            continue;
        }
        let Some(der) = b.derived_range(v) else {
            continue;
        };
        // relative to the finite ends only (an infinite one would make this 1e3)
        let mag = [der.lo, der.hi]
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = 1e-9 * (1.0 + mag.min(1e12));
        let cut_lo = var.lo > der.lo + tol;
        let cut_hi = var.hi < der.hi - tol;
        if cut_lo || cut_hi {
            let mut d = Diagnostic::warning(
                format!(
                    "bound not tight: the declared bounds [{}, {}] of `{}` cut the range [{}, {}] of its definition",
                    crate::print::listing_num(var.lo),
                    crate::print::listing_num(var.hi),
                    var.name,
                    crate::print::listing_num(der.lo),
                    crate::print::listing_num(der.hi)
                ),
                var.span,
            )
            .with_label("declared here")
            .with_note(
                "the declared bounds are used in big-M constants; points where the definition leaves them become infeasible",
            );
            if let Some(i) = b.defined_by[v] {
                d = d.with_secondary(model.items[i].source.span, "defined here");
            }
            out.push(d);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{BoolExpr, Item, Source, Var};
    use dsl::ast::{SectionKind, Span};

    fn var(name: &str, kind: VarKind, ty: VarType, b: Option<(f64, f64)>) -> Var {
        let (lo, hi, declared) = match (ty, b) {
            (VarType::Bool, _) => (0.0, 1.0, false),
            (_, Some((l, h))) => (l, h, true),
            _ => (f64::NEG_INFINITY, f64::INFINITY, false),
        };
        Var {
            name: name.into(),
            kind,
            ty,
            lo,
            hi,
            declared_bounds: declared,
            span: Span::default(),
        }
    }

    fn item(kind: ItemKind) -> Item {
        Item {
            kind,
            source: Source {
                section: SectionKind::Linear,
                line: 1,
                span: Span::default(),
                text: String::new(),
            },
        }
    }

    fn aff(terms: &[(VarId, f64)], c: f64) -> Affine {
        Affine {
            terms: terms.to_vec(),
            constant: c,
        }
        .normalize()
    }

    #[test]
    fn interval_through_linear_and_da() {
        // x in [-1, 2], u in [0, 3]; z1 = 2x - u + 1 in [-4, 5]; z2 = IF d THEN z1 ELSE -x
        let model = Model {
            name: "t".into(),
            vars: vec![
                var("x", VarKind::State, VarType::Real, Some((-1.0, 2.0))),
                var("u", VarKind::Input, VarType::Real, Some((0.0, 3.0))),
                var("z1", VarKind::Aux, VarType::Real, None),
                var("z2", VarKind::Aux, VarType::Real, None),
                var("d", VarKind::Aux, VarType::Bool, None),
            ],
            items: vec![
                item(ItemKind::Da {
                    z: 3,
                    cond: BoolExpr::Var(4),
                    then: aff(&[(2, 1.0)], 0.0),
                    then_given: None,
                    otherwise: aff(&[(0, -1.0)], 0.0),
                    else_given: None,
                }),
                item(ItemKind::Linear {
                    z: 2,
                    f: aff(&[(0, 2.0), (1, -1.0)], 1.0),
                }),
            ],
            mld_epsilon: 1e-6,
        };
        let mut b = Bounds::new(&model);
        assert_eq!(b.var(2), Ok(Interval::new(-4.0, 5.0)));
        assert_eq!(b.var(3), Ok(Interval::new(-4.0, 5.0)));
        assert_eq!(b.var(4), Ok(Interval::binary()));
        assert_eq!(
            b.affine(&aff(&[(3, -1.0), (4, 10.0)], 0.5)),
            Ok(Interval::new(-4.5, 14.5))
        );
    }

    #[test]
    fn unbounded_traced_to_root_cause() {
        let model = Model {
            name: "t".into(),
            vars: vec![
                var(
                    "x",
                    VarKind::State,
                    VarType::Real,
                    Some((0.0, f64::INFINITY)),
                ),
                var("z", VarKind::Aux, VarType::Real, None),
            ],
            items: vec![item(ItemKind::Linear {
                z: 1,
                f: aff(&[(0, -1.0)], 0.0),
            })],
            mld_epsilon: 1e-6,
        };
        let mut b = Bounds::new(&model);
        // -z = x: upper side of -z, i.e. lower side of z, which comes from upper side of x.
        match b.affine(&aff(&[(1, -1.0)], 0.0)) {
            Err(BoundProblem::Unbounded { var, trace, .. }) => {
                assert_eq!(var, 1);
                assert_eq!(trace, vec![1, 0]);
            }
            other => panic!("unexpected {other:?}"),
        }
        // z itself is bounded above by 0.
        assert_eq!(b.var(1), Ok(Interval::new(f64::NEG_INFINITY, 0.0)));
    }

    #[test]
    fn cycles_found_and_bounds_through_them_refused() {
        // z1 = z2 + x; z2 = z1 - x; z3 = z3 + 1 (self); z4 declared, = z4b; z4b = z4
        let model = Model {
            name: "t".into(),
            vars: vec![
                var("x", VarKind::State, VarType::Real, Some((0.0, 1.0))),
                var("z1", VarKind::Aux, VarType::Real, None),
                var("z2", VarKind::Aux, VarType::Real, None),
                var("z3", VarKind::Aux, VarType::Real, None),
                var("z4", VarKind::Aux, VarType::Real, Some((0.0, 1.0))),
                var("z5", VarKind::Aux, VarType::Real, None),
            ],
            items: vec![
                item(ItemKind::Linear {
                    z: 1,
                    f: aff(&[(2, 1.0), (0, 1.0)], 0.0),
                }),
                item(ItemKind::Linear {
                    z: 2,
                    f: aff(&[(1, 1.0), (0, -1.0)], 0.0),
                }),
                item(ItemKind::Linear {
                    z: 3,
                    f: aff(&[(3, 1.0)], 1.0),
                }),
                item(ItemKind::Linear {
                    z: 4,
                    f: aff(&[(5, 1.0)], 0.0),
                }),
                item(ItemKind::Linear {
                    z: 5,
                    f: aff(&[(4, 1.0)], 0.0),
                }),
            ],
            mld_epsilon: 1e-6,
        };
        let c = definition_cycles(&model);
        assert_eq!(c.self_reference, vec![(2, 3)]);
        assert_eq!(c.chains, vec![vec![1, 2, 1], vec![4, 5, 4]]);
        let mut b = Bounds::new(&model);
        assert_eq!(b.var(1), Err(vec![1, 2, 1]));
        // z5's range comes from z4's declared bounds: no cycle for bounds.
        assert_eq!(b.var(5), Ok(Interval::new(0.0, 1.0)));
        assert_eq!(chain_text(&model, &[1, 2, 1]), "z1 -> z2 -> z1");
    }
}
