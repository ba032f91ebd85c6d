//! The piecewise-affine (PWA) form of an MLD, as the Hybrid Toolbox's `pwa` and MPT3's
//! `toPWA` compute it: one region per feasible combination of the binaries (Boolean states,
//! Boolean inputs and the binary auxiliaries d), each a polyhedron `{(x, u) : H [x; u] <= K}`
//! with its affine dynamics `x+ = A x + B u + f` and outputs `y = C x + D u + g`.
//!
//! How ([`convert`]):
//! 1. `search`: a depth-first search over the binaries (Boolean x, Boolean u, then d, in
//!    MLD order) that drops a partial assignment as soon as the LP with the remaining binaries
//!    relaxed to [0, 1] is infeasible (an interval test on every row first), so a model with
//!    many binaries does not examine all 2^n combinations.
//! 2. `leaf`: at a full assignment, the rows are a polyhedron in (x, u, z); z must be an
//!    affine function of (x, u) on it. Its implicit equalities (pairs of opposite rows first,
//!    then by LP) give `z = Z [x; u] + z0` when they pin every z; otherwise the region is
//!    reported as not well posed (z not unique there). z is substituted, the region's
//!    inequalities in (x, u) are cleaned (duplicates, rows implied by the bounds, and with
//!    [`Options::minimal`] rows implied by the others, by LP), and it is dropped if empty.
//! 3. `overlap`: two regions whose (relative) interiors intersect mean d is not unique
//!    there: such pairs are reported ([`Pwa::overlaps`]).
//!
//! The bounds of x and u (`xl..xu`, `ul..uu`) bound every region. Boolean entries of x and u
//! are fixed on a region (two rows of H) and their contributions folded into f and g (their
//! columns of A, B, C, D are zero). LPs are clarabel's ([`crate::lp`]).

pub mod export;
mod leaf;
mod overlap;
mod poly;
mod search;
pub mod slice;

use crate::lp::LpOutcome;
use crate::mld::{Mat, Mld, Names, ShapeError, VecKind};

/// Settings of [`convert`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Most regions before giving up with [`PwaError::TooManyRegions`]. Default 10,000.
    pub max_regions: usize,
    /// Most search nodes (partial and full assignments tested) before giving up with
    /// [`PwaError::TooManyNodes`]. Default 1,000,000.
    pub max_nodes: usize,
    /// Drop inequalities that the others imply (one LP per row). Default `true`.
    pub minimal: bool,
    /// Check every pair of regions for intersecting interiors. Default `true`.
    pub overlaps: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_regions: 10_000,
            max_nodes: 1_000_000,
            minimal: true,
            overlaps: true,
        }
    }
}

/// Why [`convert`] gave up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PwaError {
    /// The MLD's matrices do not have the shapes its counts say.
    #[error("malformed MLD: {0}")]
    BadMld(#[from] ShapeError),
    /// The MLD lacks the names of its inputs or outputs.
    #[error("malformed MLD: names of u or y missing")]
    MissingNames,
    /// More regions than [`Options::max_regions`].
    #[error(
        "more than {limit} regions (after {nodes} search nodes); raise the limit \
         (--max-regions) if you want them all"
    )]
    TooManyRegions {
        /// The limit.
        limit: usize,
        /// Search nodes examined until then.
        nodes: usize,
    },
    /// More search nodes than [`Options::max_nodes`].
    #[error(
        "the search over the binaries passed {limit} nodes ({regions} regions so far); \
         raise the limit (--max-nodes) if you want them all"
    )]
    TooManyNodes {
        /// The limit.
        limit: usize,
        /// Regions found until then.
        regions: usize,
    },
    /// An LP failed to solve (numerical trouble).
    #[error("an LP did not solve: {lp}: {outcome:?}")]
    Solver {
        /// What the LP was for.
        lp: LpRole,
        /// What it returned (unbounded or failed).
        outcome: LpOutcome,
    },
}

/// What an LP of the conversion was for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpRole {
    /// The feasibility of a search node's relaxation.
    Relaxation,
    /// The slacks of a region's candidate rows.
    Slack,
    /// The largest ball in a region (its interior).
    Interior,
}

impl std::fmt::Display for LpRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LpRole::Relaxation => "relaxation at a search node",
            LpRole::Slack => "slack LP",
            LpRole::Interior => "interior LP",
        })
    }
}

/// A binary that the regions fix: a Boolean state, a Boolean input or a d.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binary {
    /// [`VecKind::X`], [`VecKind::U`] or [`VecKind::D`].
    pub vec: VecKind,
    /// Index in that vector (0-based).
    pub index: usize,
}

/// The affine maps of a well-posed region, over `[x; u]` (Boolean columns zero).
#[derive(Debug, Clone, PartialEq)]
pub struct Maps {
    /// nx x nx: `x+ = A x + B u + f`.
    pub a: Mat,
    /// nx x nu.
    pub b: Mat,
    /// nx.
    pub f: Vec<f64>,
    /// ny x nx: `y = C x + D u + g`.
    pub c: Mat,
    /// ny x nu.
    pub d: Mat,
    /// ny.
    pub g: Vec<f64>,
    /// nz x (nx + nu): the auxiliaries `z = Z [x; u] + z0`.
    pub z: Mat,
    /// nz.
    pub z0: Vec<f64>,
}

impl Maps {
    /// `A x + B u + f`.
    pub fn next_state(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut out = self.f.clone();
        self.a.mul_add(x, &mut out);
        self.b.mul_add(u, &mut out);
        out
    }
    /// `C x + D u + g`.
    pub fn output(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut out = self.g.clone();
        self.c.mul_add(x, &mut out);
        self.d.mul_add(u, &mut out);
        out
    }
    /// `Z [x; u] + z0`.
    pub fn aux(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let w: Vec<f64> = x.iter().chain(u).copied().collect();
        let mut out = self.z0.clone();
        self.z.mul_add(&w, &mut out);
        out
    }
}

/// One region: a combination of the binaries and the polyhedron of (x, u) where it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Values of [`Pwa::binaries`], in that order.
    pub mode: Vec<bool>,
    /// Rows over `[x; u]` (each scaled to a largest coefficient of 1): `H [x; u] <= K`.
    /// For a region that is not well posed: the rows over `[x; u; z]` (z not eliminated).
    pub h: Mat,
    /// Right-hand sides.
    pub k: Vec<f64>,
    /// Rows that hold with equality on the whole region (the two rows fixing a Boolean entry
    /// of x or u, rows of a lower-dimensional region).
    pub equality: Vec<bool>,
    /// Dimension of the region in the space of the real entries of (x, u).
    pub dim: usize,
    /// The affine maps; `None` when the region is not well posed.
    pub maps: Option<Maps>,
    /// Why the region is not well posed (which z are not unique), if it is not.
    pub problem: Option<String>,
}

impl Region {
    /// Whether `w = [x; u]` satisfies every row within `tol` (scaled by `1 + |K_i|`).
    pub fn contains(&self, w: &[f64], tol: f64) -> bool {
        if self.maps.is_none() || w.len() != self.h.ncols {
            return false;
        }
        (0..self.h.nrows).all(|i| {
            let act: f64 = self.h.row(i).iter().zip(w).map(|(a, b)| a * b).sum();
            act <= self.k[i] + tol * (1.0 + self.k[i].abs())
        })
    }
}

/// The PWA form of an MLD.
#[derive(Debug, Clone, PartialEq)]
pub struct Pwa {
    /// The SYSTEM's name.
    pub name: String,
    /// Names of the entries of x, u, y, d, z (the MLD's).
    pub names: Names,
    /// Number of states.
    pub nx: usize,
    /// Number of inputs.
    pub nu: usize,
    /// Number of outputs.
    pub ny: usize,
    /// The binaries the regions fix, in search order.
    pub binaries: Vec<Binary>,
    /// Full assignments of the binaries examined (leaves of the search).
    pub leaves: usize,
    /// Of which empty (no (x, u) in the bounds, or MUST excludes them all).
    pub empty_leaves: usize,
    /// Search nodes: partial and full assignments tested.
    pub nodes: usize,
    /// LPs solved (search, regions and overlap checks).
    pub lps: usize,
    /// The regions, in search order (binaries 0 before 1, first binary slowest).
    pub regions: Vec<Region>,
    /// Pairs of regions (indices into [`Pwa::regions`]) whose interiors intersect: d is not
    /// unique there.
    pub overlaps: Vec<(usize, usize)>,
    /// Whether the overlap check ran ([`Options::overlaps`]).
    pub overlaps_checked: bool,
}

impl Pwa {
    /// `2^n` for the n binaries (as a float: n may be large).
    pub fn combinations(&self) -> f64 {
        2f64.powi(self.binaries.len() as i32)
    }

    /// Name of a binary.
    pub fn binary_name(&self, b: Binary) -> &str {
        match b.vec {
            VecKind::X => &self.names.x[b.index],
            VecKind::U => &self.names.u[b.index],
            _ => &self.names.d[b.index],
        }
    }

    /// No region with a non-unique z and no overlapping regions (when checked).
    pub fn well_posed(&self) -> bool {
        self.overlaps.is_empty() && self.regions.iter().all(|r| r.problem.is_none())
    }

    /// The values of d in region `r`.
    pub fn d_of(&self, r: &Region) -> Vec<f64> {
        let nd = self.names.d.len();
        let mut d = vec![0.0; nd];
        for (b, &v) in self.binaries.iter().zip(&r.mode) {
            if b.vec == VecKind::D {
                d[b.index] = f64::from(u8::from(v));
            }
        }
        d
    }

    /// The mode as `name = value` pairs, comma-separated (`"-"` without binaries).
    pub fn mode_text(&self, r: &Region) -> String {
        if self.binaries.is_empty() {
            return "-".into();
        }
        self.binaries
            .iter()
            .zip(&r.mode)
            .map(|(&b, &v)| format!("{} = {}", self.binary_name(b), u8::from(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Indices of the well-posed regions containing `(x, u)` within `tol`.
    pub fn regions_at(&self, x: &[f64], u: &[f64], tol: f64) -> Vec<usize> {
        let w: Vec<f64> = x.iter().chain(u).copied().collect();
        (0..self.regions.len())
            .filter(|&i| self.regions[i].contains(&w, tol))
            .collect()
    }
}

/// The binaries of an MLD in search order: Boolean states, Boolean inputs, then d.
pub fn binaries_of(mld: &Mld) -> Vec<Binary> {
    let xs = (mld.nxr..mld.nx).map(|index| Binary {
        vec: VecKind::X,
        index,
    });
    let us = (mld.nur..mld.nu).map(|index| Binary {
        vec: VecKind::U,
        index,
    });
    let ds = (0..mld.nd).map(|index| Binary {
        vec: VecKind::D,
        index,
    });
    xs.chain(us).chain(ds).collect()
}

/// The PWA form of `mld` (see the module documentation).
pub fn convert(mld: &Mld, opts: &Options) -> Result<Pwa, PwaError> {
    mld.check_shapes()?;
    if mld.names.u.len() != mld.nu || mld.names.y.len() != mld.ny {
        return Err(PwaError::MissingNames);
    }
    let binaries = binaries_of(mld);
    let mut s = search::Search::new(mld, &binaries, opts);
    s.run()?;
    let (leaves, empty_leaves, nodes, lps) = (s.leaves, s.empty_leaves, s.nodes, s.lps);
    let regions = std::mem::take(&mut s.regions);
    drop(s);
    let mut pwa = Pwa {
        name: mld.name.clone(),
        names: mld.names.clone(),
        nx: mld.nx,
        nu: mld.nu,
        ny: mld.ny,
        binaries,
        leaves,
        empty_leaves,
        nodes,
        lps,
        regions,
        overlaps: Vec::new(),
        overlaps_checked: opts.overlaps,
    };
    if opts.overlaps {
        let (pairs, lps) = overlap::overlapping_pairs(&pwa, mld)?;
        pwa.overlaps = pairs;
        pwa.lps += lps;
    }
    Ok(pwa)
}
