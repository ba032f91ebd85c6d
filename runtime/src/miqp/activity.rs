//! Activity bounds of a row over a box of variable bounds: the one computation that presolve,
//! the branch-and-bound's propagation and its big-M tightening start from (each then applies
//! its own tolerances to what it infers).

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

impl Activity {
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
    use super::{term, Activity};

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
}
