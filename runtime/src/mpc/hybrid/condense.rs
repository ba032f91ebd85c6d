//! Condensing: the predicted states, outputs and rows of E as affine functions of the decisions
//! and of the parameters `theta = (x(0), u(-1))`, posed once into the MIQP.

use super::*;

/// An affine function `c + w . vars + th . theta` (sparse, merged, no zeros).
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Aff {
    pub(super) c: f64,
    pub(super) w: Vec<(usize, f64)>,
    pub(super) th: Vec<(usize, f64)>,
}

/// Dense accumulator for building `Aff` values.
pub(super) struct Acc {
    pub(super) c: f64,
    pub(super) w: Vec<f64>,
    pub(super) th: Vec<f64>,
}

/// A row `lo0 <= w . vars + th . theta <= hi0` of the MIQP: per step its bounds become
/// `lo0 - th . theta`, `hi0 - th . theta`.
#[derive(Debug, Clone)]
pub(super) struct ParamRow {
    pub(super) row: usize,
    pub(super) lo0: f64,
    pub(super) hi0: f64,
    pub(super) th: Vec<(usize, f64)>,
}

/// A row without variables, checked per solve: `lo0 <= th . theta <= hi0`.
#[derive(Debug, Clone)]
pub(super) struct CheckRow {
    pub(super) lo0: f64,
    pub(super) hi0: f64,
    pub(super) th: Vec<(usize, f64)>,
    pub(super) what: String,
}

/// Where the decisions of step `j` are.
#[derive(Debug, Clone)]
pub(super) struct StepVars {
    pub(super) u: usize,
    pub(super) d: usize,
    pub(super) z: usize,
}

pub(super) fn mat_nonfinite(m: &Mat) -> bool {
    m.data.iter().any(|v| !v.is_finite())
}

/// A key identifying a row's coefficients up to sign (variables then parameters, offset by
/// `usize::MAX / 2`), and the sign that makes the first coefficient positive.
pub(super) fn row_key(e: &Aff) -> (Vec<(usize, u64)>, f64) {
    let sign = if e.w.first().is_some_and(|&(_, v)| v < 0.0) {
        -1.0
    } else {
        1.0
    };
    let key =
        e.w.iter()
            .map(|&(j, v)| (j, (sign * v + 0.0).to_bits()))
            .chain(
                e.th.iter()
                    .map(|&(j, v)| (usize::MAX / 2 + j, (sign * v + 0.0).to_bits())),
            )
            .collect();
    (key, sign)
}

/// `u_i(j) - u_i(j-1)` (with `u(-1) = theta[nx..]`).
pub(super) fn du_aff(steps: &[StepVars], j: usize, i: usize, nx: usize) -> Aff {
    if j == 0 {
        Aff {
            c: 0.0,
            w: vec![(steps[0].u + i, 1.0)],
            th: vec![(nx + i, -1.0)],
        }
    } else {
        Aff {
            c: 0.0,
            w: vec![(steps[j - 1].u + i, -1.0), (steps[j].u + i, 1.0)],
            th: vec![],
        }
    }
}

/// Whether rows `a` and `b` of the MLD inequalities are exact negations (an equality pair).
pub(super) fn negated_rows(m: &Mld, a: usize, b: usize) -> bool {
    let neg = |mat: &Mat| {
        (0..mat.ncols).all(|k| {
            let (x, y) = (mat.get(a, k), mat.get(b, k));
            (x + y).abs() <= 1e-12 * (1.0 + x.abs())
        })
    };
    neg(&m.E1) && neg(&m.E2) && neg(&m.E3) && neg(&m.E4)
}

/// Whether an affine expression takes only integer values at every binary point: integer
/// coefficients on binaries only, on Boolean entries of x(0) and u(-1) only, integer constant.
pub(super) fn integral(e: &Aff, miqp: &Miqp, m: &Mld) -> bool {
    let int = |v: f64| (v - v.round()).abs() <= 1e-12;
    let nx = m.nx;
    int(e.c)
        && e.w.iter().all(|&(j, a)| miqp.vars[j].binary && int(a))
        && e.th.iter().all(|&(i, a)| {
            let boolean = if i < nx { i >= m.nxr } else { i - nx >= m.nur };
            boolean && int(a)
        })
}

impl Acc {
    pub(super) fn new(nv: usize, nth: usize) -> Self {
        Acc {
            c: 0.0,
            w: vec![0.0; nv],
            th: vec![0.0; nth],
        }
    }
    pub(super) fn clear(&mut self) {
        self.c = 0.0;
        self.w.iter_mut().for_each(|v| *v = 0.0);
        self.th.iter_mut().for_each(|v| *v = 0.0);
    }
    pub(super) fn add(&mut self, a: &Aff, s: f64) {
        if s == 0.0 {
            return;
        }
        self.c += s * a.c;
        for &(j, v) in &a.w {
            self.w[j] += s * v;
        }
        for &(j, v) in &a.th {
            self.th[j] += s * v;
        }
    }
    pub(super) fn take(&self) -> Aff {
        let sparse = |v: &[f64]| {
            v.iter()
                .enumerate()
                .filter(|(_, x)| **x != 0.0)
                .map(|(j, x)| (j, *x))
                .collect()
        };
        Aff {
            c: self.c,
            w: sparse(&self.w),
            th: sparse(&self.th),
        }
    }
}

/// The condensed MIQP being built, step by step: variables ordered by time step, rows merged
/// where they repeat, rows without variables kept as per-solve checks.
pub(super) struct Condenser<'a> {
    mld: &'a Mld,
    b: &'a Bounds,
    /// States as variables with equality rows (`Formulation::Sparse`).
    sparse: bool,
    pub(super) miqp: Miqp,
    acc: Acc,
    pub(super) steps: Vec<StepVars>,
    /// Predicted states `x(0)..x(j)` so far.
    pub(super) xs: Vec<Vec<Aff>>,
    pub(super) bin_keys: Vec<(usize, usize)>,
    pub(super) bin_table: Vec<Vec<Option<usize>>>,
    pub(super) param_rows: Vec<ParamRow>,
    pub(super) check_rows: Vec<CheckRow>,
    /// Rows posed so far by their coefficient and parameter pattern (`row_key`).
    seen: HashMap<Vec<(usize, u64)>, usize>,
}

/// `x_j` as an affine function.
fn var_aff(j: usize) -> Aff {
    Aff {
        c: 0.0,
        w: vec![(j, 1.0)],
        th: vec![],
    }
}

/// The name of entry `i` of an MLD vector, or `{p}{i+1}` where the MLD has none.
fn name_of(v: &[String], i: usize, p: &str) -> String {
    v.get(i).cloned().unwrap_or_else(|| format!("{p}{}", i + 1))
}

impl<'a> Condenser<'a> {
    pub(super) fn new(mld: &'a Mld, b: &'a Bounds, N: usize, sparse: bool) -> Self {
        let (nx, nu, nd, nz) = (mld.nx, mld.nu, mld.nd, mld.nz);
        let nth = nx + nu;
        let nmax = N * (nu + nd + nz + nx);
        // x(0) = theta[0..nx]
        let x0: Vec<Aff> = (0..nx)
            .map(|i| Aff {
                c: 0.0,
                w: vec![],
                th: vec![(i, 1.0)],
            })
            .collect();
        Condenser {
            mld,
            b,
            sparse,
            miqp: Miqp::new(format!("hybrid_mpc_{}", mld.name)),
            acc: Acc::new(nmax, nth),
            steps: Vec::with_capacity(N),
            xs: vec![x0],
            bin_keys: Vec::new(),
            bin_table: vec![vec![None; nu + nd + nx]; N],
            param_rows: Vec::new(),
            check_rows: Vec::new(),
            seen: HashMap::new(),
        }
    }

    /// Pose `lo <= e <= hi`: a per-solve check when `e` has no variable; merged into an earlier
    /// row with the same (or negated) coefficients and parameter dependence, since exactly
    /// dependent rows make the dual active set degenerate; else a new parametric row.
    fn add_row(&mut self, name: String, e: &Aff, lo: f64, hi: f64) {
        if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
            return;
        }
        let (lo0, hi0) = (lo - e.c, hi - e.c);
        if e.w.is_empty() {
            self.check_rows.push(CheckRow {
                lo0,
                hi0,
                th: e.th.clone(),
                what: name,
            });
            return;
        }
        let (key, sign) = row_key(e);
        let (lo_s, hi_s) = if sign > 0.0 { (lo0, hi0) } else { (-hi0, -lo0) };
        if let Some(&k) = self.seen.get(&key) {
            let pr: &mut ParamRow = &mut self.param_rows[k];
            // pr is stored in the key's orientation
            pr.lo0 = pr.lo0.max(lo_s);
            pr.hi0 = pr.hi0.min(hi_s);
            let row = &mut self.miqp.rows[pr.row];
            row.lo = pr.lo0;
            row.hi = pr.hi0;
            return;
        }
        let (w, th): (Vec<(usize, f64)>, Vec<(usize, f64)>) = if sign > 0.0 {
            (e.w.clone(), e.th.clone())
        } else {
            (
                e.w.iter().map(|&(j, v)| (j, -v)).collect(),
                e.th.iter().map(|&(j, v)| (j, -v)).collect(),
            )
        };
        self.seen.insert(key, self.param_rows.len());
        let row = self.miqp.add_row(name, w, lo_s, hi_s);
        self.param_rows.push(ParamRow {
            row,
            lo0: lo_s,
            hi0: hi_s,
            th,
        });
    }

    /// Step `j`: its decisions, the rows of E, `x(j+1)` with its Boolean states and bounds,
    /// and the input-increment rows.
    pub(super) fn step(&mut self, j: usize) {
        let s = self.decisions(j);
        self.e_rows(j, &s);
        self.steps.push(s);
        let s = &self.steps[j];
        let mut next = self.next_state(j, s.u, s.d, s.z);
        if self.sparse {
            self.state_variables(j, &mut next);
        } else {
            self.boolean_states(j, &mut next);
            self.state_bounds(j, &next);
        }
        self.xs.push(next);
        for i in 0..self.mld.nu {
            let lo = pick(&self.b.du_min, i, f64::NEG_INFINITY);
            let hi = pick(&self.b.du_max, i, f64::INFINITY);
            let e = du_aff(&self.steps, j, i, self.mld.nx);
            self.add_row(format!("du{}[{j}]", i + 1), &e, lo, hi);
        }
    }

    /// The variables `u(j), d(j), z(j)` within the MLD's and the configuration's bounds.
    fn decisions(&mut self, j: usize) -> StepVars {
        let (mld, b) = (self.mld, self.b);
        let (nu, nd, nz) = (mld.nu, mld.nd, mld.nz);
        let miqp = &mut self.miqp;
        let u0 = miqp.n();
        for i in 0..nu {
            let nm = format!("{}[{j}]", name_of(&mld.names.u, i, "u"));
            if i >= mld.nur {
                let v = miqp.add_binary(nm);
                self.bin_keys.push((j, i));
                self.bin_table[j][i] = Some(v);
            } else {
                let lo = mld.ul[i].max(pick(&b.u_min, i, f64::NEG_INFINITY));
                let hi = mld.uu[i].min(pick(&b.u_max, i, f64::INFINITY));
                miqp.add_var(nm, lo, hi);
            }
        }
        let d0 = miqp.n();
        for i in 0..nd {
            let v = miqp.add_binary(format!("{}[{j}]", name_of(&mld.names.d, i, "d")));
            self.bin_keys.push((j, nu + i));
            self.bin_table[j][nu + i] = Some(v);
        }
        let z0 = miqp.n();
        for i in 0..nz {
            miqp.add_var(
                format!("{}[{j}]", name_of(&mld.names.z, i, "z")),
                mld.zl[i],
                mld.zu[i],
            );
        }
        // Boolean inputs: apply the extra bounds as fixings of the binary's bounds
        for i in mld.nur..nu {
            let v = u0 + i;
            let lo = pick(&b.u_min, i, 0.0).max(mld.ul[i]).max(0.0);
            let hi = pick(&b.u_max, i, 1.0).min(mld.uu[i]).min(1.0);
            miqp.vars[v].lb = lo;
            miqp.vars[v].ub = hi;
        }
        StepVars {
            u: u0,
            d: d0,
            z: z0,
        }
    }

    /// The rows of E at step `j`: `E2 d + E3 z - E1 u - E4 x(j) <= E5` (a pair of negated
    /// equality rows as one range row).
    fn e_rows(&mut self, j: usize, s: &StepVars) {
        let mld = self.mld;
        let (nx, nu, nd, nz, ne) = (mld.nx, mld.nu, mld.nd, mld.nz, mld.ne);
        let mut r = 0;
        while r < ne {
            let pair = r + 1 < ne
                && mld.rows.get(r).is_some_and(|s| s.equality)
                && mld.rows.get(r + 1).is_some_and(|s| s.equality)
                && negated_rows(mld, r, r + 1);
            let acc = &mut self.acc;
            acc.clear();
            for i in 0..nd {
                acc.add(&var_aff(s.d + i), mld.E2.get(r, i));
            }
            for i in 0..nz {
                acc.add(&var_aff(s.z + i), mld.E3.get(r, i));
            }
            for i in 0..nu {
                acc.add(&var_aff(s.u + i), -mld.E1.get(r, i));
            }
            for i in 0..nx {
                acc.add(&self.xs[j][i], -mld.E4.get(r, i));
            }
            let e = acc.take();
            let lo = if pair {
                -mld.E5[r + 1]
            } else {
                f64::NEG_INFINITY
            };
            let label = mld
                .rows
                .get(r)
                .map(|s| format!("E{}_l{}[{j}]", r + 1, s.line))
                .unwrap_or_else(|| format!("E{}[{j}]", r + 1));
            self.add_row(label, &e, lo, mld.E5[r]);
            r += if pair { 2 } else { 1 };
        }
    }

    /// `x(j+1) = A x(j) + B1 u(j) + B2 d(j) + B3 z(j) + B5`.
    fn next_state(&mut self, j: usize, u0: usize, d0: usize, z0: usize) -> Vec<Aff> {
        let mld = self.mld;
        let (nx, nu, nd, nz) = (mld.nx, mld.nu, mld.nd, mld.nz);
        let acc = &mut self.acc;
        let mut next = Vec::with_capacity(nx);
        for i in 0..nx {
            acc.clear();
            acc.c = mld.B5[i];
            for k in 0..nx {
                acc.add(&self.xs[j][k], mld.A.get(i, k));
            }
            for k in 0..nu {
                acc.add(&var_aff(u0 + k), mld.B1.get(i, k));
            }
            for k in 0..nd {
                acc.add(&var_aff(d0 + k), mld.B2.get(i, k));
            }
            for k in 0..nz {
                acc.add(&var_aff(z0 + k), mld.B3.get(i, k));
            }
            next.push(acc.take());
        }
        next
    }

    /// Boolean states of `x(j+1)` that are not integral by construction get a binary, equal to
    /// them by an equality row.
    fn boolean_states(&mut self, j: usize, next: &mut [Aff]) {
        let mld = self.mld;
        let (nu, nd, nx) = (mld.nu, mld.nd, mld.nx);
        for i in mld.nxr..nx {
            if integral(&next[i], &self.miqp, mld) {
                continue;
            }
            let v = self
                .miqp
                .add_binary(format!("{}[{}]", name_of(&mld.names.x, i, "x"), j + 1));
            self.bin_keys.push((j, nu + nd + i));
            self.bin_table[j][nu + nd + i] = Some(v);
            let mut e = next[i].clone();
            e.w.push((v, -1.0));
            self.add_row(format!("xbool{}[{}]", i + 1, j + 1), &e, 0.0, 0.0);
            next[i] = var_aff(v);
        }
    }

    /// Sparse form: `x(j+1)` as variables within the MLD's and the configuration's state
    /// bounds (Boolean states as binaries), each tied to its affine expression by an equality
    /// row.
    fn state_variables(&mut self, j: usize, next: &mut [Aff]) {
        let (mld, b) = (self.mld, self.b);
        let (nu, nd, nx) = (mld.nu, mld.nd, mld.nx);
        for i in 0..nx {
            let name = format!("{}[{}]", name_of(&mld.names.x, i, "x"), j + 1);
            let v = if i >= mld.nxr {
                let v = self.miqp.add_binary(name);
                self.bin_keys.push((j, nu + nd + i));
                self.bin_table[j][nu + nd + i] = Some(v);
                let var = &mut self.miqp.vars[v];
                var.lb = mld.xl[i].max(pick(&b.x_min, i, 0.0)).max(0.0);
                var.ub = mld.xu[i].min(pick(&b.x_max, i, 1.0)).min(1.0);
                v
            } else {
                let lo = mld.xl[i].max(pick(&b.x_min, i, f64::NEG_INFINITY));
                let hi = mld.xu[i].min(pick(&b.x_max, i, f64::INFINITY));
                self.miqp.add_var(name, lo, hi)
            };
            let mut e = next[i].clone();
            e.w.push((v, -1.0));
            self.add_row(format!("dyn{}[{}]", i + 1, j + 1), &e, 0.0, 0.0);
            next[i] = var_aff(v);
        }
    }

    /// The MLD's and the configuration's state bounds on `x(j+1)` (0/1 on Boolean states that
    /// are not a single binary).
    fn state_bounds(&mut self, j: usize, next: &[Aff]) {
        let (mld, b) = (self.mld, self.b);
        for (i, e) in next.iter().enumerate() {
            let boolean = i >= mld.nxr;
            let single_binary = boolean
                && e.c == 0.0
                && e.th.is_empty()
                && e.w.len() == 1
                && e.w[0].1 == 1.0
                && self.miqp.vars[e.w[0].0].binary;
            if single_binary {
                continue;
            }
            let (dl, dh) = if boolean {
                (0.0, 1.0)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            };
            let lo = mld.xl[i].max(pick(&b.x_min, i, dl)).max(dl);
            let hi = mld.xu[i].min(pick(&b.x_max, i, dh)).min(dh);
            self.add_row(format!("xb{}[{}]", i + 1, j + 1), e, lo, hi);
        }
    }

    /// The outputs on the penalised steps (`y(1)..y(N)` without feed-through, else
    /// `y(0)..y(N-1)`) with their bounds, and the first such step.
    pub(super) fn outputs(&mut self, N: usize) -> (Vec<Vec<Aff>>, usize) {
        let (mld, b) = (self.mld, self.b);
        let (nx, nu, ny, nd, nz) = (mld.nx, mld.nu, mld.ny, mld.nd, mld.nz);
        let feedthrough = [&mld.D1, &mld.D2, &mld.D3]
            .iter()
            .any(|m| m.data.iter().any(|v| *v != 0.0));
        let out_from = if feedthrough { 0 } else { 1 };
        let mut ys: Vec<Vec<Aff>> = Vec::with_capacity(N);
        for t in out_from..out_from + N {
            let mut yt = Vec::with_capacity(ny);
            for i in 0..ny {
                let acc = &mut self.acc;
                acc.clear();
                acc.c = mld.D5[i];
                for k in 0..nx {
                    acc.add(&self.xs[t][k], mld.C.get(i, k));
                }
                if t < N {
                    let s = &self.steps[t];
                    for k in 0..nu {
                        acc.add(&var_aff(s.u + k), mld.D1.get(i, k));
                    }
                    for k in 0..nd {
                        acc.add(&var_aff(s.d + k), mld.D2.get(i, k));
                    }
                    for k in 0..nz {
                        acc.add(&var_aff(s.z + k), mld.D3.get(i, k));
                    }
                }
                yt.push(acc.take());
            }
            if b.y_min.is_some() || b.y_max.is_some() {
                for (i, e) in yt.iter().enumerate() {
                    self.add_row(
                        format!("yb{}[{t}]", i + 1),
                        e,
                        pick(&b.y_min, i, f64::NEG_INFINITY),
                        pick(&b.y_max, i, f64::INFINITY),
                    );
                }
            }
            ys.push(yt);
        }
        (ys, out_from)
    }

    /// The terminal polyhedron `H x(N) <= h`.
    pub(super) fn terminal(&mut self, t: &Terminal, N: usize) {
        for (r, (hrow, &hr)) in t.H.iter().zip(&t.h).enumerate() {
            self.acc.clear();
            for (k, &v) in hrow.iter().enumerate() {
                self.acc.add(&self.xs[N][k], v);
            }
            let e = self.acc.take();
            self.add_row(format!("terminal{}", r + 1), &e, f64::NEG_INFINITY, hr);
        }
    }
}
