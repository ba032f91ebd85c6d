//! The one printer of numbers and affine forms, for every output of the compiler. Two styles,
//! both visible to users (and pinned by snapshots):
//! - [`Style::Source`], the compiler's messages and source maps: `2*x + z(2) - 1`, numbers as
//!   short as they read exactly (`0.1`, `1e-7` as `0.0000001`; below 1e-9 and from 1e12 on in
//!   scientific notation, `1e-13`, `1e300`);
//! - [`Style::Listing`], the text listing of an MLD and the tightening report:
//!   `2 x - u + 1.5`, numbers with at most 10 significant digits, `Inf`, `NaN`.
//!
//! [`exact`] is the machine format (JSON, MATLAB): the shortest text that reads back the same.

use crate::ir::Affine;

/// How [`num`] and [`affine`] write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// `2*x + 1`: the text of items in messages and source maps.
    Source,
    /// `2 x + 1`: listings and reports for people.
    Listing,
}

/// A number in `style`.
pub fn num(v: f64, style: Style) -> String {
    match style {
        Style::Source => {
            if v == v.trunc() && v.abs() < 1e12 {
                format!("{}", v as i64)
            } else if v.is_finite() && (v.abs() >= 1e12 || v.abs() < 1e-9) {
                // `1e300`, `1e-13` rather than hundreds of digits (still exact)
                format!("{v:e}")
            } else {
                format!("{v}")
            }
        }
        Style::Listing => readable(v),
    }
}

/// Integers without a decimal point, others with up to 10 significant digits (scientific
/// notation for very small or large magnitudes), `Inf` / `-Inf` / `NaN`.
fn readable(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "Inf".into() } else { "-Inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if a.fract() == 0.0 && a < 1e15 {
        return format!("{}", v as i64);
    }
    if !(1e-4..1e10).contains(&a) {
        let s = format!("{:.9e}", v);
        // trim zeros of the mantissa: 1.500000000e-5 -> 1.5e-5
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        return s;
    }
    let digits = (9 - a.log10().floor() as i32).clamp(0, 14) as usize;
    let s = format!("{:.*}", digits, v);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A magnitude for a message about scaling: four significant digits, in scientific notation
/// from 1e6 on and below 1e-3 (`2e9`, `1.235e13`, `6.5e-9`, `0.25`, `6135`).
pub fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return readable(v);
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        return readable(format!("{v:.3e}").parse().unwrap_or(v));
    }
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s,
    }
}

/// A number exactly (shortest text that reads back to the same `f64`), for machine formats.
pub fn exact(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "Inf".into() } else { "-Inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    if v.fract() == 0.0 && v.abs() < 1e15 {
        return format!("{}", v as i64);
    }
    let a = v.abs();
    if (1e-5..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// An affine form in `style` (`2*x - u + 1` or `2 x - u + 1`; the constant alone if there are
/// no terms), names from `name`.
pub fn affine(f: &Affine, name: &dyn Fn(usize) -> String, style: Style) -> String {
    let times = match style {
        Style::Source => "*",
        Style::Listing => " ",
    };
    let mut s = String::new();
    for (k, &(v, c)) in f.terms.iter().enumerate() {
        let (sign, mag) = if c < 0.0 { ("-", -c) } else { ("+", c) };
        if k == 0 {
            if sign == "-" {
                s.push('-');
            }
        } else {
            s.push_str(&format!(" {sign} "));
        }
        if mag != 1.0 {
            s.push_str(&num(mag, style));
            s.push_str(times);
        }
        s.push_str(&name(v));
    }
    if s.is_empty() {
        return num(f.constant, style);
    }
    if f.constant != 0.0 {
        let (sign, mag) = if f.constant < 0.0 {
            ("-", -f.constant)
        } else {
            ("+", f.constant)
        };
        s.push_str(&format!(" {sign} {}", num(mag, style)));
    }
    s
}

/// [`num`] in the listing style: `2`, `0.1`, `Inf` (the exports', the tightening report's and
/// the lowering's messages' numbers).
pub fn listing_num(v: f64) -> String {
    num(v, Style::Listing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        let l = |v| num(v, Style::Listing);
        assert_eq!(l(3.0), "3");
        assert_eq!(l(-0.5), "-0.5");
        assert_eq!(l(1e-6), "1e-6");
        assert_eq!(l(0.1 + 0.2), "0.3");
        assert_eq!(l(f64::INFINITY), "Inf");
        assert_eq!(l(-2.5e12), "-2500000000000");
        assert_eq!(l(1.0 / 3.0), "0.3333333333");
        assert_eq!(num(0.1 + 0.2, Style::Source), "0.30000000000000004");
        assert_eq!(num(-3.0, Style::Source), "-3");
        assert_eq!(num(1e-7, Style::Source), "0.0000001");
        assert_eq!(num(1e-13, Style::Source), "1e-13");
        assert_eq!(num(-1e300, Style::Source), "-1e300");
        assert_eq!(num(2.5e15, Style::Source), "2.5e15");
        assert_eq!(num(999999999999.0, Style::Source), "999999999999");
        assert_eq!(num(1e12, Style::Source), "1e12");
        assert_eq!(short(2e9), "2e9");
        assert_eq!(short(1.23456e13), "1.235e13");
        assert_eq!(short(-6.5e-9), "-6.5e-9");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(6134.732713), "6135");
        assert_eq!(exact(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(exact(1e-6).parse::<f64>().ok(), Some(1e-6));
        assert_eq!(exact(-7.0), "-7");
    }

    #[test]
    fn affine_forms() {
        let names = |v: usize| ["x", "u", "z"][v].to_string();
        let f = Affine {
            terms: vec![(0, 2.0), (1, -1.0), (2, 1.0)],
            constant: -1.5,
        };
        assert_eq!(affine(&f, &names, Style::Listing), "2 x - u + z - 1.5");
        assert_eq!(affine(&f, &names, Style::Source), "2*x - u + z - 1.5");
        let g = Affine {
            terms: vec![(1, -1.0)],
            constant: 0.0,
        };
        assert_eq!(affine(&g, &names, Style::Listing), "-u");
        assert_eq!(affine(&Affine::constant(0.0), &names, Style::Listing), "0");
    }
}
