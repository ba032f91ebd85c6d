//! Which slice of a PWA form to draw, from the words of `hysc pwa --axes A,B --fix NAME=VALUE`:
//! the two axes by name, the fixed values of the other entries of `[x; u]` (given, else 0 when
//! the bounds allow, else the middle of the bounds), and the note that says so.

use super::pwa::SlicePlot;
use compiler::mld::Mld;

/// Why `--axes` or `--fix` do not describe a slice of the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SliceSpecError {
    /// `--axes` is not two names separated by a comma (the text).
    #[error("--axes: expected two names separated by a comma, got `{0}`")]
    AxesForm(String),
    /// A name that is no state or input.
    #[error("{flag}: `{name}` is not a state or input of the model (they are: {})", .known.join(", "))]
    Unknown {
        /// `--axes` or `--fix`.
        flag: &'static str,
        /// The name given.
        name: String,
        /// The names of x and u.
        known: Vec<String>,
    },
    /// The same entry on both axes.
    #[error("--axes: the two axes must differ")]
    SameAxes,
    /// A Boolean entry on an axis (its name).
    #[error("--axes: `{0}` is Boolean; the axes must be real entries")]
    BooleanAxis(String),
    /// An axis without a finite, non-empty range.
    #[error("--axes: `{name}` has no finite range to draw (bounds [{lo}, {hi}])")]
    NoRange {
        /// The axis.
        name: String,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// A `--fix` without `=` (the text).
    #[error("--fix: expected NAME=VALUE, got `{0}`")]
    FixForm(String),
    /// A `--fix` value that is not a finite number.
    #[error("--fix {name}: `{value}` is not a finite number")]
    FixValue {
        /// The name as written.
        name: String,
        /// The value as written.
        value: String,
    },
    /// A `--fix` of an axis (the name).
    #[error("--fix: `{0}` is on an axis")]
    FixOnAxis(String),
    /// A Boolean fixed to another value than 0 or 1 (the name).
    #[error("--fix: `{0}` is Boolean: give 0 or 1")]
    FixBoolean(String),
    /// A fixed value outside the entry's bounds.
    #[error("--fix: {name} = {value} is outside its bounds [{lo}, {hi}]")]
    FixOutside {
        /// The name as written.
        name: String,
        /// The value.
        value: f64,
        /// The lower bound.
        lo: f64,
        /// The upper bound.
        hi: f64,
    },
}

/// The names of `[x; u]`.
fn names(m: &Mld) -> impl Iterator<Item = &String> {
    m.names.x.iter().chain(&m.names.u)
}

/// The entry of `[x; u]` called `name`.
fn entry(m: &Mld, name: &str, flag: &'static str) -> Result<usize, SliceSpecError> {
    names(m)
        .position(|n| n == name)
        .ok_or_else(|| SliceSpecError::Unknown {
            flag,
            name: name.to_string(),
            known: names(m).cloned().collect(),
        })
}

/// Bounds of entry `j` of `[x; u]` and whether it is Boolean.
fn bounds(m: &Mld, j: usize) -> (f64, f64, bool) {
    if j < m.nx {
        (m.xl[j], m.xu[j], j >= m.nxr)
    } else {
        let i = j - m.nx;
        (m.ul[i], m.uu[i], i >= m.nur)
    }
}

/// The value an entry takes when `--fix` does not give one: 0 when the bounds allow, else the
/// middle of finite bounds, else the finite one.
fn default_value(lo: f64, hi: f64) -> f64 {
    if lo <= 0.0 && 0.0 <= hi {
        0.0
    } else if lo.is_finite() && hi.is_finite() {
        0.5 * (lo + hi)
    } else if lo.is_finite() {
        lo
    } else {
        hi
    }
}

impl SlicePlot {
    /// The slice of `m` that `--axes` (`axes`, `A,B`) and `--fix` (`fix`, `NAME=VALUE` each)
    /// describe.
    pub fn from_args(m: &Mld, axes: &str, fix: &[String]) -> Result<SlicePlot, SliceSpecError> {
        let names_given: Vec<&str> = axes.split(',').map(str::trim).collect();
        let [n0, n1] = names_given[..] else {
            return Err(SliceSpecError::AxesForm(axes.to_string()));
        };
        let a = [entry(m, n0, "--axes")?, entry(m, n1, "--axes")?];
        if a[0] == a[1] {
            return Err(SliceSpecError::SameAxes);
        }
        let mut range = [(0.0, 0.0); 2];
        for (k, &j) in a.iter().enumerate() {
            let (lo, hi, boolean) = bounds(m, j);
            let name = names_given[k].to_string();
            if boolean {
                return Err(SliceSpecError::BooleanAxis(name));
            }
            if !lo.is_finite() || !hi.is_finite() || hi <= lo {
                return Err(SliceSpecError::NoRange { name, lo, hi });
            }
            range[k] = (lo, hi);
        }
        let (at, given) = fixed_values(m, a, fix)?;
        Ok(SlicePlot {
            axes: a,
            note: note(m, a, &at, &given),
            at: at
                .into_iter()
                .map(|v| if v.is_nan() { 0.0 } else { v })
                .collect(),
            range,
        })
    }
}

/// The value of every entry of `[x; u]` but the axes (NaN on the axes), and which were given.
fn fixed_values(
    m: &Mld,
    a: [usize; 2],
    fix: &[String],
) -> Result<(Vec<f64>, Vec<bool>), SliceSpecError> {
    let nw = m.nx + m.nu;
    let mut at = vec![f64::NAN; nw];
    let mut given = vec![false; nw];
    for f in fix {
        let (name, value) = f
            .split_once('=')
            .ok_or_else(|| SliceSpecError::FixForm(f.clone()))?;
        let j = entry(m, name.trim(), "--fix")?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| SliceSpecError::FixValue {
                name: name.to_string(),
                value: value.to_string(),
            })?;
        let (lo, hi, boolean) = bounds(m, j);
        if a.contains(&j) {
            return Err(SliceSpecError::FixOnAxis(name.to_string()));
        }
        if boolean && v != 0.0 && v != 1.0 {
            return Err(SliceSpecError::FixBoolean(name.to_string()));
        }
        if v < lo || v > hi {
            return Err(SliceSpecError::FixOutside {
                name: name.to_string(),
                value: v,
                lo,
                hi,
            });
        }
        at[j] = v;
        given[j] = true;
    }
    for j in (0..nw).filter(|j| !a.contains(j) && !given[*j]) {
        let (lo, hi, _) = bounds(m, j);
        at[j] = default_value(lo, hi);
    }
    Ok((at, given))
}

/// The line under the title: the value of every entry off the axes, `(default)` where not given.
fn note(m: &Mld, a: [usize; 2], at: &[f64], given: &[bool]) -> String {
    let parts: Vec<String> = names(m)
        .enumerate()
        .filter(|(j, _)| !a.contains(j))
        .map(|(j, name)| {
            let how = if given[j] { "" } else { " (default)" };
            format!("{name} = {}{how}", compiler::export::num(at[j]))
        })
        .collect();
    if parts.is_empty() {
        "no other entries of x and u".to_string()
    } else {
        format!("fixed: {}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use compiler::mld::Names;

    /// x = [p (real, [-1, 2]), b (Boolean)], u = [v (real, [1, 3])].
    fn mld() -> Mld {
        let mut m = Mld {
            nx: 2,
            nxr: 1,
            nxb: 1,
            nu: 1,
            nur: 1,
            ..Default::default()
        };
        m.xl = vec![-1.0, 0.0];
        m.xu = vec![2.0, 1.0];
        m.ul = vec![1.0];
        m.uu = vec![3.0];
        m.names = Names {
            x: vec!["p".into(), "b".into()],
            u: vec!["v".into()],
            ..Default::default()
        };
        m
    }

    #[test]
    fn defaults_and_given_values() {
        let m = mld();
        let s = SlicePlot::from_args(&m, "p, v", &[]).unwrap();
        assert_eq!(s.axes, [0, 2]);
        assert_eq!(s.range, [(-1.0, 2.0), (1.0, 3.0)]);
        assert_eq!(s.at, vec![0.0, 0.0, 0.0]);
        assert_eq!(s.note, "fixed: b = 0 (default)");
        let s = SlicePlot::from_args(&m, "p,b", &[]).unwrap_err();
        assert_eq!(s, SliceSpecError::BooleanAxis("b".into()));
        let s = SlicePlot::from_args(&m, "v,p", &["b=1".into()]).unwrap();
        assert_eq!(s.at, vec![0.0, 1.0, 0.0]);
        assert_eq!(s.note, "fixed: b = 1");
    }

    #[test]
    fn bad_words_are_errors_naming_them() {
        let m = mld();
        let e = |axes: &str, fix: &[&str]| {
            let fix: Vec<String> = fix.iter().map(|s| s.to_string()).collect();
            SlicePlot::from_args(&m, axes, &fix)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e("p", &[]),
            "--axes: expected two names separated by a comma, got `p`"
        );
        assert_eq!(
            e("p,q", &[]),
            "--axes: `q` is not a state or input of the model (they are: p, b, v)"
        );
        assert_eq!(e("p,p", &[]), "--axes: the two axes must differ");
        assert_eq!(e("p,v", &["b"]), "--fix: expected NAME=VALUE, got `b`");
        assert_eq!(e("p,v", &["b=x"]), "--fix b: `x` is not a finite number");
        assert_eq!(e("p,v", &["p=0"]), "--fix: `p` is on an axis");
        assert_eq!(e("p,v", &["b=0.5"]), "--fix: `b` is Boolean: give 0 or 1");
        assert_eq!(
            e("b,v", &[]),
            "--axes: `b` is Boolean; the axes must be real entries"
        );
        let mut m = mld();
        m.uu[0] = f64::INFINITY;
        let s = SlicePlot::from_args(&m, "p,v", &[]).unwrap_err();
        assert_eq!(
            s.to_string(),
            "--axes: `v` has no finite range to draw (bounds [1, inf])"
        );
    }
}
