//! The propagation engine: activity bounds of a row `lo <= a'x <= hi` over a box of variable
//! bounds, the infeasibility tests on them, the bounds each term's variable gets from the other
//! terms, and what those bounds say about a binary. Presolve (`miqp::presolve`), the
//! branch-and-bound's node propagation and its rounding heuristic (`bnb::propagate`) and its
//! big-M tightening all compute with these functions; each applies the results with its own
//! documented tolerances (presolve's in `PresolveSettings`, the search's in
//! `PropagationSettings`). The compiler's `check` keeps an independent propagation of its own,
//! so that it does not share a bug with the solver it checks.

/// The least and largest value of `a . x` over `l <= x <= u`, as finite parts and counts of
/// infinite terms, with the size of the terms (for relative tolerances) and the largest range
/// of one term.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Activity {
    /// Sum of the finite lower contributions.
    pub min: f64,
    /// Number of terms whose lower contribution is `-inf`.
    pub min_inf: usize,
    /// Sum of the finite upper contributions.
    pub max: f64,
    /// Number of terms whose upper contribution is `+inf`.
    pub max_inf: usize,
    /// Sum of the absolute finite contributions (both sides).
    pub mag: f64,
    /// Largest `hi - lo` of one term (`inf` when a term's range is undefined).
    pub range: f64,
}

/// The contribution range `(lo, hi)` of the term `a x` for `l <= x <= u`.
#[inline]
pub(crate) fn term(a: f64, l: f64, u: f64) -> (f64, f64) {
    if a > 0.0 {
        (a * l, a * u)
    } else {
        (a * u, a * l)
    }
}

/// What the implied bounds of a binary's variable say about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinaryImplication {
    /// Both values remain possible.
    Free,
    /// The binary must be 0.
    Zero,
    /// The binary must be 1.
    One,
    /// Neither value is possible: the row cannot be satisfied.
    Neither,
}

/// A binary whose variable has implied bounds `[nl, nu]`, with tolerance `t` in its units:
/// 1 is excluded when `nu < 1 - t`, 0 when `nl > t`.
#[inline]
pub(crate) fn binary_implication(nl: f64, nu: f64, t: f64) -> BinaryImplication {
    match (nu < 1.0 - t, nl > t) {
        (true, true) => BinaryImplication::Neither,
        (true, false) => BinaryImplication::Zero,
        (false, true) => BinaryImplication::One,
        (false, false) => BinaryImplication::Free,
    }
}

impl Activity {
    /// The activity of the terms `a_j x_j` over `l <= x <= u` (`terms` yields `(j, a_j)`).
    #[inline]
    pub(crate) fn of_row(
        terms: impl Iterator<Item = (usize, f64)>,
        l: &[f64],
        u: &[f64],
    ) -> Activity {
        let mut act = Activity::default();
        for (j, a) in terms {
            act.add(a, l[j], u[j]);
        }
        act
    }

    /// The least activity exceeds `hi` by more than `tol` (the row's `<= hi` side fails).
    #[inline]
    pub(crate) fn min_exceeds(&self, hi: f64, tol: f64) -> bool {
        self.min_inf == 0 && self.min > hi + tol
    }

    /// The largest activity is below `lo` by more than `tol` (the row's `>= lo` side fails).
    #[inline]
    pub(crate) fn max_below(&self, lo: f64, tol: f64) -> bool {
        self.max_inf == 0 && self.max < lo - tol
    }

    /// The sides of `lo <= a'x <= hi` that can imply a bound on one term: `(lo side, hi side)`,
    /// each finite with at most one infinite contribution on its side.
    #[inline]
    pub(crate) fn usable_sides(&self, lo: f64, hi: f64) -> (bool, bool) {
        (
            lo > f64::NEG_INFINITY && self.max_inf <= 1,
            hi < f64::INFINITY && self.min_inf <= 1,
        )
    }

    /// The bounds `(nl, nu)` that `lo <= a'x <= hi` implies on `x_j` through the other terms,
    /// for the term `a x_j` whose contribution range is `(lo_c, hi_c)` (the one in this
    /// activity) and the usable sides from [`Activity::usable_sides`]; infinite where a side
    /// implies nothing.
    #[inline]
    pub(crate) fn implied_bounds(
        &self,
        a: f64,
        (lo_c, hi_c): (f64, f64),
        (lo, hi): (f64, f64),
        (use_lo, use_hi): (bool, bool),
    ) -> (f64, f64) {
        let mut amax = f64::INFINITY; // a x_j <= amax
        let mut amin = f64::NEG_INFINITY; // a x_j >= amin
        if use_hi {
            let others = if lo_c == f64::NEG_INFINITY {
                (self.min_inf == 1).then_some(self.min)
            } else {
                (self.min_inf == 0).then_some(self.min - lo_c)
            };
            if let Some(o) = others {
                amax = hi - o;
            }
        }
        if use_lo {
            let others = if hi_c == f64::INFINITY {
                (self.max_inf == 1).then_some(self.max)
            } else {
                (self.max_inf == 0).then_some(self.max - hi_c)
            };
            if let Some(o) = others {
                amin = lo - o;
            }
        }
        let (nl, nu) = if a > 0.0 {
            (amin / a, amax / a)
        } else {
            (amax / a, amin / a)
        };
        (
            if nl.is_nan() { f64::NEG_INFINITY } else { nl },
            if nu.is_nan() { f64::INFINITY } else { nu },
        )
    }

    /// Add the term `a x`, `l <= x <= u`.
    #[inline]
    pub(crate) fn add(&mut self, a: f64, l: f64, u: f64) {
        let (lo_c, hi_c) = term(a, l, u);
        if lo_c == f64::NEG_INFINITY {
            self.min_inf += 1;
        } else {
            self.min += lo_c;
            self.mag += lo_c.abs();
        }
        if hi_c == f64::INFINITY {
            self.max_inf += 1;
        } else {
            self.max += hi_c;
            self.mag += hi_c.abs();
        }
        let w = hi_c - lo_c;
        self.range = if w.is_nan() {
            f64::INFINITY
        } else {
            self.range.max(w)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::{binary_implication, term, Activity, BinaryImplication};

    #[test]
    fn activity_of_mixed_terms() {
        let mut a = Activity::default();
        a.add(2.0, -1.0, 3.0); // [-2, 6]
        a.add(-1.0, 0.0, f64::INFINITY); // [-inf, 0]
        a.add(0.5, 2.0, 2.0); // [1, 1]
        assert_eq!((a.min, a.min_inf, a.max, a.max_inf), (-1.0, 1, 7.0, 0));
        assert_eq!(a.mag, 2.0 + 6.0 + 0.0 + 1.0 + 1.0);
        assert_eq!(a.range, f64::INFINITY);
        assert_eq!(term(-2.0, 1.0, 4.0), (-8.0, -2.0));
    }

    #[test]
    fn implied_bounds_from_the_other_terms() {
        // x + 2 y <= 4 with x in [1, 3], y in [0, 5]: y <= (4 - 1) / 2, x <= 4 - 0
        let (l, u) = ([1.0, 0.0], [3.0, 5.0]);
        let act = Activity::of_row([(0, 1.0), (1, 2.0)].into_iter(), &l, &u);
        let sides = act.usable_sides(f64::NEG_INFINITY, 4.0);
        assert_eq!(sides, (false, true));
        assert!(!act.min_exceeds(4.0, 0.0) && act.min_exceeds(0.5, 0.1));
        let by_y = act.implied_bounds(2.0, term(2.0, 0.0, 5.0), (f64::NEG_INFINITY, 4.0), sides);
        assert_eq!(by_y, (f64::NEG_INFINITY, 1.5));
        let by_x = act.implied_bounds(1.0, term(1.0, 1.0, 3.0), (f64::NEG_INFINITY, 4.0), sides);
        assert_eq!(by_x, (f64::NEG_INFINITY, 4.0));
        // -x <= -2 alone: x >= 2
        let act = Activity::of_row([(0, -1.0)].into_iter(), &l, &u);
        let sides = act.usable_sides(f64::NEG_INFINITY, -2.0);
        let b = act.implied_bounds(-1.0, term(-1.0, 1.0, 3.0), (f64::NEG_INFINITY, -2.0), sides);
        assert_eq!(b, (2.0, f64::INFINITY));
    }

    #[test]
    fn binary_implications() {
        assert_eq!(binary_implication(0.0, 0.4, 1e-9), BinaryImplication::Zero);
        assert_eq!(binary_implication(0.6, 1.0, 1e-9), BinaryImplication::One);
        assert_eq!(
            binary_implication(0.6, 0.4, 1e-9),
            BinaryImplication::Neither
        );
        assert_eq!(binary_implication(0.0, 1.0, 1e-9), BinaryImplication::Free);
        assert_eq!(
            binary_implication(-1.0, 1.0 - 1e-12, 1e-9),
            BinaryImplication::Free
        );
    }
}
