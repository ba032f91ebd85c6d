//! Lowering: every item of the scalar [`crate::ir::Model`] to rows of the MLD, with bounds from
//! [`crate::bounds`], clauses from [`crate::logic`], and the assembly into an [`Mld`] in HYSDEL 2's
//! variable order. Entry point: [`build_mld`].
//!
//! One file per section kind: [`ad`] (AD and the binaries of comparisons), [`da`], [`logic`]
//! (LOGIC and the clause machinery shared by AUTOMATA, Boolean outputs and logic MUST),
//! [`linear`], [`must`], [`dynamics`] (CONTINUOUS, AUTOMATA, OUTPUT).
//!
//! Internally a row is an [`Affine`] `f` over column ids meaning `f <= 0`; ids below
//! `model.vars.len()` are the model's variables, the others binaries added here.

pub mod ad;
pub mod da;
pub mod dynamics;
pub mod hygiene;
pub mod linear;
pub mod logic;
pub mod must;

use crate::bounds::{self, BoundProblem, Bounds, Interval};
use crate::ir::{Affine, Item, Model, VarId, VarKind, VarType};
use crate::logic::CnfBuilder;
use crate::mld::{ColumnOrigin, Mat, Mld, RowSource, Slot, VecKind};
use dsl::diagnostic::Diagnostic;
use std::collections::{HashMap, HashSet};

pub use hygiene::Hygiene;

/// Settings of the lowering.
#[derive(Debug, Clone, PartialEq)]
pub struct LowerOptions {
    /// Overrides the model's `MLD_epsilon` for every AD item without its own eps.
    pub epsilon: Option<f64>,
    /// Most clauses the distribution of one disjunction may give before sub-formulas get
    /// Tseitin auxiliaries (at least 1).
    pub max_clauses: usize,
    /// Thresholds of the numerical-hygiene warnings (badly scaled coefficients, big-M, eps
    /// against a condition's range).
    pub hygiene: Hygiene,
}

impl Default for LowerOptions {
    fn default() -> Self {
        LowerOptions {
            epsilon: None,
            max_clauses: 16,
            hygiene: Hygiene::default(),
        }
    }
}

impl LowerOptions {
    /// Check the settings: an error if they are not usable.
    pub fn validate(&self) -> Result<(), LowerOptionsError> {
        if let Some(e) = self.epsilon {
            if !(e.is_finite() && e > 0.0) {
                return Err(LowerOptionsError::Epsilon(e));
            }
        }
        if self.max_clauses == 0 {
            return Err(LowerOptionsError::MaxClauses);
        }
        if !self.hygiene.is_valid() {
            return Err(LowerOptionsError::Hygiene);
        }
        Ok(())
    }
}

/// Why [`LowerOptions::validate`] refused the settings.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LowerOptionsError {
    /// [`LowerOptions::epsilon`] is not a positive finite number (the value given).
    #[error("epsilon must be a positive number, got {0}")]
    Epsilon(f64),
    /// [`LowerOptions::max_clauses`] is 0.
    #[error("max_clauses must be at least 1")]
    MaxClauses,
    /// A threshold of [`LowerOptions::hygiene`] is not a positive number (or the ratio is
    /// below 1).
    #[error("the numerical-hygiene thresholds must be positive numbers (the ratio at least 1)")]
    Hygiene,
}

/// One big-M site: the range of an affine form that a lowering used as big-M constants.
#[derive(Debug, Clone, PartialEq)]
pub struct BigM {
    /// Index of the item in [`Model::items`].
    pub item: usize,
    /// Ordinal of the site within the item's lowering.
    pub ordinal: usize,
    /// What the range is of (`h = x - 1`, `THEN x + u`, ...).
    pub what: String,
    /// The affine form (over column ids).
    pub f: Affine,
    /// Lower bound used.
    pub lo: f64,
    /// Upper bound used.
    pub hi: f64,
    /// Whether the bounds were given in the source (`[min, max, eps]`): never tightened.
    pub given: bool,
}

/// What [`build_mld`] produces.
#[derive(Debug, Clone)]
pub struct LowerOutput {
    /// The MLD.
    pub mld: Mld,
    /// Warnings (bound not tight, cycles, always-true conditions, ...).
    pub warnings: Vec<Diagnostic>,
    /// Every big-M site with the range used.
    pub big_m: Vec<BigM>,
}

/// Big-M ranges that replace the interval-arithmetic ones, per `(item, ordinal)` site of
/// [`BigM`] (what [`crate::tighten`] finds).
pub type Overrides = HashMap<(usize, usize), Interval>;

/// A binary added by the compiler.
#[derive(Debug, Clone)]
pub(crate) struct Added {
    name: String,
    item: usize,
    meaning: String,
}

/// A row `f <= 0` with its source.
#[derive(Debug, Clone)]
pub(crate) struct PendingRow {
    f: Affine,
    src: RowSource,
}

/// The lowering state.
pub(crate) struct Ctx<'m> {
    model: &'m Model,
    eps: f64,
    max_clauses: usize,
    bounds: Bounds,
    rows: Vec<PendingRow>,
    added: Vec<Added>,
    cnf: CnfBuilder,
    cmp_memo: HashMap<(Vec<(usize, u64)>, u64), usize>,
    diags: Vec<Diagnostic>,
    /// Next-state form per model state id.
    x_def: HashMap<VarId, (Affine, RowSource)>,
    /// Output form per model output id.
    y_def: HashMap<VarId, (Affine, RowSource)>,
    cur: usize,
    ordinal: usize,
    n_tseitin: usize,
    n_cmp: usize,
    sites: Vec<BigM>,
    overrides: Overrides,
    /// Variables of cycles already reported as errors (to skip the warning).
    cycle_errors: HashSet<VarId>,
    hygiene: Hygiene,
    hygiene_pending: Vec<hygiene::Pending>,
    /// Length of `hygiene_pending` before the current item was lowered.
    hygiene_item_start: usize,
}

/// HYSDEL 2's variable order: x, u, y with the reals first, then the Booleans (each in
/// declaration order); the declared d (BOOL aux) and z (REAL aux).
struct Layout {
    xs: Vec<VarId>,
    nxr: usize,
    us: Vec<VarId>,
    nur: usize,
    ys: Vec<VarId>,
    nyr: usize,
    ds_decl: Vec<VarId>,
    zs: Vec<VarId>,
}

impl Layout {
    fn of(model: &Model) -> Layout {
        let n = model.vars.len();
        let order = |kind: VarKind| -> (Vec<VarId>, usize) {
            let reals: Vec<VarId> = (0..n)
                .filter(|&v| model.vars[v].kind == kind && model.vars[v].ty == VarType::Real)
                .collect();
            let nr = reals.len();
            let mut all = reals;
            all.extend(
                (0..n).filter(|&v| model.vars[v].kind == kind && model.vars[v].ty == VarType::Bool),
            );
            (all, nr)
        };
        let (xs, nxr) = order(VarKind::State);
        let (us, nur) = order(VarKind::Input);
        let (ys, nyr) = order(VarKind::Output);
        let (aux, _) = order(VarKind::Aux);
        let zs: Vec<VarId> = aux
            .iter()
            .copied()
            .filter(|&v| model.vars[v].ty == VarType::Real)
            .collect();
        let ds_decl: Vec<VarId> = aux
            .iter()
            .copied()
            .filter(|&v| model.vars[v].ty == VarType::Bool)
            .collect();
        Layout {
            xs,
            nxr,
            us,
            nur,
            ys,
            nyr,
            ds_decl,
            zs,
        }
    }
}

fn f64_key(v: f64) -> u64 {
    (v + 0.0).to_bits()
}

impl<'m> Ctx<'m> {
    fn new(model: &'m Model, opts: &LowerOptions) -> Self {
        Ctx {
            model,
            eps: opts.epsilon.unwrap_or(model.mld_epsilon),
            max_clauses: opts.max_clauses.max(1),
            bounds: Bounds::new(model),
            rows: Vec::new(),
            added: Vec::new(),
            cnf: CnfBuilder::new(opts.max_clauses),
            cmp_memo: HashMap::new(),
            diags: Vec::new(),
            x_def: HashMap::new(),
            y_def: HashMap::new(),
            cur: 0,
            ordinal: 0,
            n_tseitin: 0,
            n_cmp: 0,
            sites: Vec::new(),
            overrides: HashMap::new(),
            cycle_errors: HashSet::new(),
            hygiene: opts.hygiene,
            hygiene_pending: Vec::new(),
            hygiene_item_start: 0,
        }
    }

    fn item(&self) -> &'m Item {
        &self.model.items[self.cur]
    }

    /// Name of a column (model variable or added binary).
    pub(crate) fn name(&self, c: usize) -> String {
        let n = self.model.vars.len();
        if c < n {
            self.model.vars[c].name.clone()
        } else {
            self.added
                .get(c - n)
                .map(|a| a.name.clone())
                .unwrap_or_else(|| format!("#{c}"))
        }
    }

    /// An affine form over columns as text.
    pub(crate) fn affine_text(&self, f: &Affine) -> String {
        crate::print::affine(f, &|c| self.name(c), crate::print::Style::Listing)
    }

    /// A new binary column standing for `meaning`.
    pub(crate) fn new_binary(&mut self, prefix: &str, meaning: String) -> usize {
        let k = if prefix == "_t" {
            self.n_tseitin += 1;
            self.n_tseitin
        } else {
            self.n_cmp += 1;
            self.n_cmp
        };
        self.added.push(Added {
            name: format!("{prefix}{k}"),
            item: self.cur,
            meaning,
        });
        self.model.vars.len() + self.added.len() - 1
    }

    fn source(&self, part: String, equality: bool) -> RowSource {
        let it = self.item();
        RowSource {
            section: it.source.section,
            line: it.source.line,
            text: it.source.text.clone(),
            part,
            equality,
            item: Some(self.cur),
            span: it.source.span,
        }
    }

    /// Emit the row `f <= 0`. A row without variables is dropped when true; when false it is
    /// an error ("never holds").
    pub(crate) fn emit(&mut self, f: Affine, part: String) {
        let f = f.normalize();
        if self.row_not_finite(&f, &part) {
            return;
        }
        if f.terms.is_empty() {
            if f.constant > 1e-9 {
                self.row_always_false(&part);
            }
            return;
        }
        let src = self.source(part, false);
        self.rows.push(PendingRow { f, src });
    }

    /// Emit the equality `f == 0` as the two rows `f <= 0`, `-f <= 0`, marked as equalities.
    pub(crate) fn emit_eq(&mut self, f: Affine, part: String) {
        let f = f.normalize();
        if self.row_not_finite(&f, &part) {
            return;
        }
        if f.terms.is_empty() {
            if f.constant.abs() > 1e-9 {
                self.row_always_false(&part);
            }
            return;
        }
        let neg = f.clone().scale(-1.0);
        let src = self.source(part, true);
        self.rows.push(PendingRow {
            f,
            src: src.clone(),
        });
        self.rows.push(PendingRow { f: neg, src });
    }

    /// An error (and true) when a row has a coefficient or constant that is not finite: the
    /// net behind the checks of expressions and big-M ranges.
    fn row_not_finite(&mut self, f: &Affine, part: &str) -> bool {
        if f.constant.is_finite() && f.terms.iter().all(|t| t.1.is_finite()) {
            return false;
        }
        let it = self.item();
        self.diags.push(
            Diagnostic::error(
                format!(
                    "a row of {} is not finite ({part}): the values overflow floating point",
                    section_item(it)
                ),
                it.source.span,
            )
            .with_label("not a finite number")
            .with_note("help: declare tighter bounds or rescale the model"),
        );
        true
    }

    fn row_always_false(&mut self, part: &str) {
        let it = self.item();
        let what = if part.is_empty() {
            String::new()
        } else {
            format!(" ({part})")
        };
        self.diags.push(
            Diagnostic::error(
                format!(
                    "this item can never hold: `{}` reduces to a constant false row{what}",
                    it.source.text
                ),
                it.source.span,
            )
            .with_label("always false"),
        );
    }

    /// The range of `f` for a big-M of the current item: the given bounds if any, else the
    /// (possibly tightened) interval; `None` after reporting why it cannot be computed.
    pub(crate) fn site_bound(
        &mut self,
        f: &Affine,
        given: Option<(f64, f64)>,
        what: String,
    ) -> Option<Interval> {
        let ordinal = self.ordinal;
        self.ordinal += 1;
        let (b, is_given) = if let Some((lo, hi)) = given {
            (Interval::new(lo, hi), true)
        } else if let Some(&b) = self.overrides.get(&(self.cur, ordinal)) {
            (b, false)
        } else {
            match self.bounds.affine(f) {
                Ok(b) => (b, false),
                Err(p) => {
                    self.report_bound_problem(p, &what);
                    return None;
                }
            }
        };
        if self.range_not_finite(b, &what) {
            return None;
        }
        self.sites.push(BigM {
            item: self.cur,
            ordinal,
            what,
            f: f.clone(),
            lo: b.lo,
            hi: b.hi,
            given: is_given,
        });
        Some(b)
    }

    fn report_bound_problem(&mut self, p: BoundProblem, what: &str) {
        let it = self.item();
        let model = self.model;
        match p {
            BoundProblem::Unbounded { var, trace, upper } => {
                let root = *trace.last().unwrap_or(&var);
                let side = if upper { "upper" } else { "lower" };
                let vname = &model.vars[var].name;
                let mut d = Diagnostic::error(
                    format!(
                        "failed to compute bounds: `{vname}` has no {side} bound, and {} needs one for a big-M constant",
                        section_item(it)
                    ),
                    it.source.span,
                )
                .with_label(format!("big-M of {what}"));
                if trace.len() > 1 {
                    d = d.with_note(format!(
                        "`{vname}` is unbounded through its definitions: {}",
                        bounds::chain_text(model, &trace)
                    ));
                }
                let rv = &model.vars[root];
                d = d
                    .with_secondary(rv.span, format!("`{}` declared here", rv.name))
                    .with_note(format!(
                        "help: declare bounds, e.g. `REAL {} [lo, hi];`{}",
                        rv.name,
                        if it.source.section == dsl::ast::SectionKind::Ad
                            || it.source.section == dsl::ast::SectionKind::Da
                        {
                            ", or give `[min, max, eps]` after the expression"
                        } else {
                            ""
                        }
                    ));
                self.diags.push(d);
            }
            BoundProblem::Cycle { var, chain } => {
                if chain.len() <= 2 {
                    // self-reference: reported by the cycle analysis
                    return;
                }
                self.cycle_errors.extend(chain.iter().copied());
                self.diags.push(
                    Diagnostic::error(
                        format!(
                            "failed to compute bounds: the bound of `{}` would have to be computed through the cycle {}",
                            model.vars[var].name,
                            bounds::chain_text(model, &chain)
                        ),
                        it.source.span,
                    )
                    .with_label(format!("big-M of {what}"))
                    .with_note("help: declare bounds on one of the variables of the cycle"),
                );
            }
        }
    }

    fn lower_all(&mut self) {
        let cycles = bounds::definition_cycles(self.model);
        for &(i, v) in &cycles.self_reference {
            let it = &self.model.items[i];
            self.diags.push(
                Diagnostic::error(
                    format!(
                        "recursive definition: `{}` is defined using itself",
                        self.model.vars[v].name
                    ),
                    it.source.span,
                )
                .with_label(format!("`{}` on both sides", self.model.vars[v].name)),
            );
        }
        let not_tight = bounds::not_tight_warnings(self.model, &mut self.bounds);
        self.diags.extend(not_tight);
        for i in 0..self.model.items.len() {
            self.cur = i;
            self.ordinal = 0;
            self.hygiene_item_start = self.hygiene_pending.len();
            if !self.item_not_finite() {
                self.lower_item();
                self.scan_coefficients();
            }
        }
        self.flush_hygiene();
        for chain in &cycles.chains {
            if chain.iter().any(|v| self.cycle_errors.contains(v)) {
                continue;
            }
            let mut d = Diagnostic::warning(
                format!(
                    "cyclic definitions {}: the MLD may not be well posed (`hysc check` tells)",
                    bounds::chain_text(self.model, chain)
                ),
                self.model.vars[chain[0]].span,
            );
            for &v in &chain[..chain.len() - 1] {
                if let Some(i) = self.bounds.defined_by[v] {
                    d = d.with_secondary(
                        self.model.items[i].source.span,
                        format!("defines `{}`", self.model.vars[v].name),
                    );
                }
            }
            self.diags.push(d);
        }
    }

    fn lower_item(&mut self) {
        use crate::ir::ItemKind as K;
        let item = self.item();
        match &item.kind {
            K::Ad { d, h, given } => self.lower_ad(*d, h, given),
            K::Da {
                z,
                cond,
                then,
                then_given,
                otherwise,
                else_given,
            } => self.lower_da(*z, cond, then, then_given, otherwise, else_given),
            K::Logic { d, expr } => self.lower_logic(*d, expr),
            K::Linear { z, f } => self.lower_linear(*z, f),
            K::Continuous { x, f } => self.lower_continuous(*x, f),
            K::Automata { x, expr } => self.lower_automata(*x, expr),
            K::MustAffine { f, rel } => self.lower_must_affine(f, *rel),
            K::MustLogic { expr } => self.lower_must_logic(expr),
            K::OutputReal { y, f } => self.lower_output_real(*y, f),
            K::OutputBool { y, expr } => self.lower_output_bool(*y, expr),
        }
    }

    /// Check that `v` is a variable of the expected type; report otherwise.
    pub(crate) fn expect_var(&mut self, v: VarId, ty: VarType, kinds: &[VarKind]) -> bool {
        let it = self.item();
        match self.model.vars.get(v) {
            Some(var) if var.ty == ty && kinds.contains(&var.kind) => true,
            Some(var) => {
                self.diags.push(Diagnostic::error(
                    format!(
                        "left-hand side `{}` has the wrong kind for {}",
                        var.name,
                        section_item(it)
                    ),
                    it.source.span,
                ));
                false
            }
            None => {
                self.diags.push(Diagnostic::error(
                    format!(
                        "internal: variable #{v} out of range in {}",
                        section_item(it)
                    ),
                    it.source.span,
                ));
                false
            }
        }
    }

    /// Assemble the MLD: the variable order, the columns (slots, names, origins), the
    /// bounds, the state-update and output rows, the inequalities.
    fn assemble(&mut self) -> Mld {
        let model = self.model;
        let n = model.vars.len();
        let lay = Layout::of(model);
        let nd = lay.ds_decl.len() + self.added.len();
        let mut mld = Mld::empty(
            &model.name,
            lay.xs.len(),
            lay.us.len(),
            lay.ys.len(),
            nd,
            lay.zs.len(),
        );
        mld.nxr = lay.nxr;
        mld.nxb = lay.xs.len() - lay.nxr;
        mld.nur = lay.nur;
        mld.nub = lay.us.len() - lay.nur;
        mld.nyr = lay.nyr;
        mld.nyb = lay.ys.len() - lay.nyr;
        let slot = self.slots(&lay);
        mld.var_slots = slot[..n]
            .iter()
            .map(|s| {
                s.unwrap_or(Slot {
                    vec: VecKind::Z,
                    index: usize::MAX,
                })
            })
            .collect();
        self.names_and_origins(&mut mld, &lay);
        self.variable_bounds(&mut mld, &lay);
        // dynamics and outputs
        mld.x_rows = vec![None; lay.xs.len()];
        mld.y_rows = vec![None; lay.ys.len()];
        let x_def = std::mem::take(&mut self.x_def);
        let y_def = std::mem::take(&mut self.y_def);
        let dynamics = [&mut mld.A, &mut mld.B1, &mut mld.B2, &mut mld.B3];
        self.place_rows(
            &x_def,
            &lay.xs,
            &slot,
            dynamics,
            &mut mld.B5,
            &mut mld.x_rows,
        );
        let outputs = [&mut mld.C, &mut mld.D1, &mut mld.D2, &mut mld.D3];
        self.place_rows(
            &y_def,
            &lay.ys,
            &slot,
            outputs,
            &mut mld.D5,
            &mut mld.y_rows,
        );
        self.place_inequalities(&mut mld, &slot);
        mld
    }

    /// Where every column goes: model variables by `lay`, the added binaries after the
    /// declared d.
    fn slots(&self, lay: &Layout) -> Vec<Option<Slot>> {
        let n = self.model.vars.len();
        let mut slot: Vec<Option<Slot>> = vec![None; n + self.added.len()];
        let mut place = |ids: &[VarId], vec: VecKind| {
            for (i, &v) in ids.iter().enumerate() {
                slot[v] = Some(Slot { vec, index: i });
            }
        };
        place(&lay.xs, VecKind::X);
        place(&lay.us, VecKind::U);
        place(&lay.ys, VecKind::Y);
        place(&lay.ds_decl, VecKind::D);
        place(&lay.zs, VecKind::Z);
        for k in 0..self.added.len() {
            slot[n + k] = Some(Slot {
                vec: VecKind::D,
                index: lay.ds_decl.len() + k,
            });
        }
        slot
    }

    /// The names and origins of every column.
    fn names_and_origins(&self, mld: &mut Mld, lay: &Layout) {
        let model = self.model;
        let nm = |ids: &[VarId]| ids.iter().map(|&v| model.vars[v].name.clone()).collect();
        let org = |ids: &[VarId]| ids.iter().map(|&v| ColumnOrigin::Declared(v)).collect();
        mld.names.x = nm(&lay.xs);
        mld.names.u = nm(&lay.us);
        mld.names.y = nm(&lay.ys);
        mld.names.z = nm(&lay.zs);
        mld.names.d = nm(&lay.ds_decl);
        mld.names
            .d
            .extend(self.added.iter().map(|a| a.name.clone()));
        mld.columns.x = org(&lay.xs);
        mld.columns.u = org(&lay.us);
        mld.columns.y = org(&lay.ys);
        mld.columns.z = org(&lay.zs);
        mld.columns.d = org(&lay.ds_decl);
        mld.columns
            .d
            .extend(self.added.iter().map(|a| ColumnOrigin::Added {
                item: a.item,
                meaning: a.meaning.clone(),
            }));
    }

    /// The bounds of x and u (declared), y (declared or derived) and z (derived).
    fn variable_bounds(&mut self, mld: &mut Mld, lay: &Layout) {
        let model = self.model;
        for (i, &v) in lay.xs.iter().enumerate() {
            mld.xl[i] = model.vars[v].lo;
            mld.xu[i] = model.vars[v].hi;
        }
        for (i, &v) in lay.us.iter().enumerate() {
            mld.ul[i] = model.vars[v].lo;
            mld.uu[i] = model.vars[v].hi;
        }
        for (i, &v) in lay.ys.iter().enumerate() {
            let var = &model.vars[v];
            let b = if var.ty == VarType::Bool {
                Interval::binary()
            } else if var.declared_bounds {
                Interval::new(var.lo, var.hi)
            } else {
                self.bounds.var(v).unwrap_or(Interval::unbounded())
            };
            mld.yl[i] = b.lo;
            mld.yu[i] = b.hi;
        }
        for (i, &v) in lay.zs.iter().enumerate() {
            let b = self.bounds.var(v).unwrap_or(Interval::unbounded());
            mld.zl[i] = b.lo;
            mld.zu[i] = b.hi;
        }
    }

    /// The inequalities `E2 d + E3 z <= E1 u + E4 x + E5` from the pending rows `f <= 0`.
    fn place_inequalities(&mut self, mld: &mut Mld, slot: &[Option<Slot>]) {
        let ne = self.rows.len();
        mld.ne = ne;
        mld.E1 = Mat::zeros(ne, mld.nu);
        mld.E2 = Mat::zeros(ne, mld.nd);
        mld.E3 = Mat::zeros(ne, mld.nz);
        mld.E4 = Mat::zeros(ne, mld.nx);
        mld.E5 = vec![0.0; ne];
        let rows = std::mem::take(&mut self.rows);
        for (r, row) in rows.iter().enumerate() {
            for &(c, a) in &row.f.terms {
                match slot.get(c).copied().flatten() {
                    Some(Slot {
                        vec: VecKind::X,
                        index,
                    }) => mld.E4.add(r, index, -a),
                    Some(Slot {
                        vec: VecKind::U,
                        index,
                    }) => mld.E1.add(r, index, -a),
                    Some(Slot {
                        vec: VecKind::D,
                        index,
                    }) => mld.E2.add(r, index, a),
                    Some(Slot {
                        vec: VecKind::Z,
                        index,
                    }) => mld.E3.add(r, index, a),
                    _ => self.output_read(c, &row.src),
                }
            }
            mld.E5[r] = -row.f.constant;
        }
        mld.rows = rows.into_iter().map(|r| r.src).collect();
    }

    /// The state-update (or output) rows: for each variable of `vars` defined in `defs`, its
    /// coefficients on x, u, d, z into `mats` (A, B1, B2, B3 or C, D1, D2, D3), its constant
    /// into `constant` and its source into `sources`.
    fn place_rows(
        &mut self,
        defs: &HashMap<VarId, (Affine, RowSource)>,
        vars: &[VarId],
        slot: &[Option<Slot>],
        mats: [&mut Mat; 4],
        constant: &mut [f64],
        sources: &mut [Option<RowSource>],
    ) {
        let [on_x, on_u, on_d, on_z] = mats;
        for (i, v) in vars.iter().enumerate() {
            let Some((f, src)) = defs.get(v) else {
                continue;
            };
            for &(c, a) in &f.terms {
                match slot.get(c).copied().flatten() {
                    Some(Slot {
                        vec: VecKind::X,
                        index,
                    }) => on_x.add(i, index, a),
                    Some(Slot {
                        vec: VecKind::U,
                        index,
                    }) => on_u.add(i, index, a),
                    Some(Slot {
                        vec: VecKind::D,
                        index,
                    }) => on_d.add(i, index, a),
                    Some(Slot {
                        vec: VecKind::Z,
                        index,
                    }) => on_z.add(i, index, a),
                    _ => self.output_read(c, src),
                }
            }
            constant[i] = f.constant;
            sources[i] = Some(src.clone());
        }
    }

    fn output_read(&mut self, c: usize, src: &RowSource) {
        self.diags.push(Diagnostic::error(
            format!(
                "expression contains an output variable: `{}` may not be read",
                self.name(c)
            ),
            src.span,
        ));
    }
}

/// `AD item `d = x <= 0``: how messages name the current item.
pub(crate) fn section_item(it: &Item) -> String {
    format!(
        "the {} item `{}`",
        it.source.section.keyword(),
        it.source.text
    )
}

/// The keyword of a section: [`dsl::ast::SectionKind::keyword`] (kept for the exports).
pub fn section_name(s: dsl::ast::SectionKind) -> &'static str {
    s.keyword()
}

/// Lower `model` to an MLD. All errors of the stage are reported at once (with the warnings);
/// on success the warnings come with the result.
pub fn build_mld(model: &Model, opts: &LowerOptions) -> Result<LowerOutput, Vec<Diagnostic>> {
    lower_with(model, opts, &Overrides::new())
}

/// [`build_mld`] with big-M ranges overridden per `(item, ordinal)` site.
pub fn lower_with(
    model: &Model,
    opts: &LowerOptions,
    overrides: &Overrides,
) -> Result<LowerOutput, Vec<Diagnostic>> {
    if let Err(e) = opts.validate() {
        return Err(vec![Diagnostic::error(
            format!("invalid compiler settings: {e}"),
            Default::default(),
        )]);
    }
    let mut ctx = Ctx::new(model, opts);
    ctx.overrides = overrides.clone();
    for (i, v) in model.vars.iter().enumerate() {
        if v.ty == VarType::Real && v.lo > v.hi {
            ctx.diags.push(Diagnostic::error(
                format!(
                    "lower bound larger than upper bound for `{}` (variable #{i})",
                    v.name
                ),
                v.span,
            ));
        }
    }
    ctx.lower_all();
    let mld = ctx.assemble();
    if ctx.diags.iter().any(|d| d.is_error()) {
        return Err(ctx.diags);
    }
    Ok(LowerOutput {
        mld,
        warnings: ctx.diags,
        big_m: ctx.sites,
    })
}
