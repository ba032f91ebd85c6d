//! "Did you mean" suggestions: the one edit distance of every crate, and the two ways it
//! picks a candidate (keywords for the parser, declared names for the compiler).

/// What [`distance`] counts as one edit, besides insertions, deletions and substitutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Metric {
    /// Compare ASCII letters without regard to case.
    pub ignore_case: bool,
    /// A transposition of two neighbours is one edit (optimal string alignment); without it,
    /// the Levenshtein distance.
    pub transpositions: bool,
}

impl Metric {
    /// Keywords: case-insensitive, transpositions count one (`INPTU` is 1 from `INPUT`).
    pub const KEYWORD: Metric = Metric {
        ignore_case: true,
        transpositions: true,
    };
    /// Names: case-sensitive Levenshtein distance.
    pub const NAME: Metric = Metric {
        ignore_case: false,
        transpositions: false,
    };
}

/// The edit distance between `a` and `b` under `m`.
pub fn distance(a: &str, b: &str, m: Metric) -> usize {
    let fold = |s: &str| -> Vec<char> {
        if m.ignore_case {
            s.to_ascii_uppercase().chars().collect()
        } else {
            s.chars().collect()
        }
    };
    let (a, b) = (fold(a), fold(b));
    let (n, k) = (a.len(), b.len());
    let mut d = vec![vec![0usize; k + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, x) in d[0].iter_mut().enumerate() {
        *x = j;
    }
    for i in 1..=n {
        for j in 1..=k {
            let c = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + c);
            if m.transpositions && i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][k]
}

/// The closest keyword among `cands` ([`Metric::KEYWORD`]), if close enough to be a likely
/// misspelling: at most a third of the keyword's length (at least 1) away, and not the word
/// itself; words of 40 characters or more get none.
pub fn keyword(word: &str, cands: &[&'static str]) -> Option<&'static str> {
    if word.len() > 40 {
        return None;
    }
    cands
        .iter()
        .copied()
        .filter(|c| close_to_keyword(word, c))
        .min_by_key(|c| distance(word, c, Metric::KEYWORD))
}

/// Whether `word` is a likely misspelling of `kw` (the test of [`keyword`]).
pub fn close_to_keyword(word: &str, kw: &str) -> bool {
    word != kw && word.len() < 40 && distance(word, kw, Metric::KEYWORD) <= (kw.len() / 3).max(1)
}

/// The candidate name closest to `name` ([`Metric::NAME`]): at most 2 edits and fewer than
/// `name` has characters; the first of equally close ones.
pub fn name<'s>(name: &str, cands: impl IntoIterator<Item = &'s str>) -> Option<&'s str> {
    cands
        .into_iter()
        .map(|c| (distance(c, name, Metric::NAME), c))
        .filter(|(d, _)| *d <= 2 && *d < name.len())
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("kitten", "sitting", Metric::KEYWORD), 3);
        assert_eq!(distance("kitten", "sitting", Metric::NAME), 3);
        assert_eq!(distance("", "ab", Metric::NAME), 2);
        assert_eq!(distance("x1", "x1", Metric::NAME), 0);
        assert_eq!(distance("ab", "ba", Metric::NAME), 2);
        assert_eq!(distance("ab", "BA", Metric::KEYWORD), 1);
    }

    #[test]
    fn keywords_and_names() {
        let imp = ["AUX", "AD", "DA", "LOGIC", "LINEAR", "CONTINUOUS", "MUST"];
        assert_eq!(keyword("CONTINOUS", &imp), Some("CONTINUOUS"));
        assert_eq!(keyword("Real", &["REAL", "BOOL"]), Some("REAL"));
        assert_eq!(keyword("xyz", &imp), None);
        assert_eq!(keyword("INPTU", &["STATE", "INPUT"]), Some("INPUT"));
        assert_eq!(name("tmep", ["temp", "T"]), Some("temp"));
        assert_eq!(name("x", ["y"]), None);
    }
}
