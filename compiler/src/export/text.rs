//! A readable listing of the MLD: the columns with names, kinds, bounds and origins; the state
//! update and outputs as equations; every inequality as `terms <= constant` beside the item it
//! comes from (section, line, text, and which part of the lowering it is).

use super::{affine_text, num};
use crate::ir::Affine;
use crate::mld::{ColumnOrigin, Mat, Mld, RowSource};

struct Cols<'a> {
    m: &'a Mld,
}

impl Cols<'_> {
    /// Column ids: x, then u, then d, then z.
    fn name(&self, c: usize) -> String {
        let m = self.m;
        let (nx, nu, nd) = (m.nx, m.nu, m.nd);
        if c < nx {
            m.names.x[c].clone()
        } else if c < nx + nu {
            m.names.u[c - nx].clone()
        } else if c < nx + nu + nd {
            m.names.d[c - nx - nu].clone()
        } else {
            m.names.z[c - nx - nu - nd].clone()
        }
    }
}

/// Row `i` of `c + M0 x + M1 u + M2 d + M3 z` as an affine form over the listing's variables
/// (x, u, d, z in that order; `sizes` = nx, nu, nd).
fn xudz_row(mats: [&Mat; 4], c: f64, i: usize, sizes: [usize; 3]) -> Affine {
    let [nx, nu, nd] = sizes;
    let mut f = Affine::constant(c);
    for (mat, offset) in mats.into_iter().zip([0, nx, nx + nu, nx + nu + nd]) {
        add_row(&mut f, mat, i, offset, 1.0);
    }
    f
}

fn add_row(f: &mut Affine, mat: &Mat, r: usize, offset: usize, sign: f64) {
    for j in 0..mat.ncols {
        let v = mat.get(r, j);
        if v != 0.0 {
            f.terms.push((offset + j, sign * v));
        }
    }
}

fn source_text(r: &RowSource) -> String {
    let mut s = format!("{} line {}: {}", r.section.keyword(), r.line, r.text);
    if !r.part.is_empty() {
        s.push_str(&format!("  [{}]", r.part));
    }
    s
}

fn origin_text(m: &Mld, o: &ColumnOrigin) -> String {
    match o {
        ColumnOrigin::Declared(_) => "declared".into(),
        ColumnOrigin::Added { item, meaning } => {
            let at = m
                .rows
                .iter()
                .find(|r| r.item == Some(*item))
                .map(|r| format!(" for {} line {}", r.section.keyword(), r.line))
                .unwrap_or_default();
            format!("added{at}: {meaning}")
        }
    }
}

/// One vector of columns: letter, names, lower and upper bounds, number of reals, origins.
type Group<'a> = (
    &'a str,
    &'a Vec<String>,
    &'a Vec<f64>,
    &'a Vec<f64>,
    usize,
    &'a Vec<ColumnOrigin>,
);

fn pad(s: &str, w: usize) -> String {
    let n = s.chars().count();
    if n >= w {
        format!("{s}  ")
    } else {
        format!("{s}{}", " ".repeat(w - n))
    }
}

/// The listing.
pub fn to_text(m: &Mld) -> String {
    let cols = Cols { m };
    let name = |c: usize| cols.name(c);
    let (nx, nu, nd) = (m.nx, m.nu, m.nd);
    let mut s = String::new();
    s.push_str(&format!("MLD of SYSTEM {}\n", m.name));
    s.push_str("  x(k+1) = A x + B1 u + B2 d + B3 z + B5\n");
    s.push_str("  y(k)   = C x + D1 u + D2 d + D3 z + D5\n");
    s.push_str("  E2 d + E3 z <= E1 u + E4 x + E5\n");
    s.push_str(&format!(
        "nx = {} (nxr {}, nxb {}), nu = {} (nur {}, nub {}), ny = {} (nyr {}, nyb {}), nd = {}, nz = {}, ne = {}\n",
        m.nx, m.nxr, m.nxb, m.nu, m.nur, m.nub, m.ny, m.nyr, m.nyb, m.nd, m.nz, m.ne
    ));
    let groups: [Group; 5] = [
        ("x", &m.names.x, &m.xl, &m.xu, m.nxr, &m.columns.x),
        ("u", &m.names.u, &m.ul, &m.uu, m.nur, &m.columns.u),
        ("y", &m.names.y, &m.yl, &m.yu, m.nyr, &m.columns.y),
        ("d", &m.names.d, &m.dl, &m.du, 0, &m.columns.d),
        ("z", &m.names.z, &m.zl, &m.zu, usize::MAX, &m.columns.z),
    ];
    s.push_str("\ncolumns\n");
    for (g, names, lo, hi, nreal, origins) in groups {
        for (i, n) in names.iter().enumerate() {
            let ty = if i < nreal { "real" } else { "bool" };
            let origin = origins
                .get(i)
                .map(|o| origin_text(m, o))
                .unwrap_or_default();
            let head = format!("  {g}({}) {n}", i + 1);
            s.push_str(&format!(
                "{}{} [{}, {}]  {origin}\n",
                pad(&head, 24),
                ty,
                num(lo[i]),
                num(hi[i])
            ));
        }
    }
    s.push_str("\nstate update x(k+1)\n");
    for i in 0..m.nx {
        let f = xudz_row([&m.A, &m.B1, &m.B2, &m.B3], m.B5[i], i, [nx, nu, nd]);
        let eq = format!("  {}(k+1) = {}", m.names.x[i], affine_text(&f, &name));
        let src = match m.x_rows.get(i).and_then(|r| r.as_ref()) {
            Some(r) => source_text(r),
            None => "never updated: next value 0".into(),
        };
        s.push_str(&format!("{}{src}\n", pad(&eq, 44)));
    }
    s.push_str("\noutputs y(k)\n");
    for i in 0..m.ny {
        let f = xudz_row([&m.C, &m.D1, &m.D2, &m.D3], m.D5[i], i, [nx, nu, nd]);
        let eq = format!("  {} = {}", m.names.y[i], affine_text(&f, &name));
        let src = match m.y_rows.get(i).and_then(|r| r.as_ref()) {
            Some(r) => source_text(r),
            None => "never defined".into(),
        };
        s.push_str(&format!("{}{src}\n", pad(&eq, 44)));
    }
    s.push_str("\ninequalities (rows of E; \"=\" marks the two halves of an equality)\n");
    for r in 0..m.ne {
        let mut f = Affine::default();
        add_row(&mut f, &m.E4, r, 0, -1.0);
        add_row(&mut f, &m.E1, r, nx, -1.0);
        add_row(&mut f, &m.E2, r, nx + nu, 1.0);
        add_row(&mut f, &m.E3, r, nx + nu + nd, 1.0);
        let lhs = affine_text(&f, &name);
        let src = m.rows.get(r);
        let mark = if src.is_some_and(|s| s.equality) {
            "="
        } else {
            " "
        };
        let row = format!("  {:>4}{mark} {lhs} <= {}", r + 1, num(m.E5[r]));
        let src = src.map(source_text).unwrap_or_default();
        s.push_str(&format!("{}{src}\n", pad(&row, 44)));
    }
    s
}
