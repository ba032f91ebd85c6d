//! Decimation of the drawn lines to at most [`MAX_POINTS`] points, and the finite samples of a
//! series.

use super::geometry::finite3;
use super::MAX_POINTS;
use crate::scenario::Vec3;

/// Every k-th point and the last, at most `max` points.
pub(super) fn decimate_stride<T: Copy>(pts: &[T], max: usize) -> Vec<T> {
    let max = max.max(2);
    if pts.len() <= max {
        return pts.to_vec();
    }
    let k = pts.len().div_ceil(max - 1);
    let last = pts.len() - 1;
    let mut idx: Vec<usize> = (0..pts.len()).step_by(k).collect();
    if idx.last() != Some(&last) {
        idx.push(last);
    }
    idx.into_iter().map(|i| pts[i]).collect()
}

/// The first and last point and, per bucket, the lowest and highest value in index order: at
/// most `max` points with the extremes kept.
pub(super) fn decimate_minmax(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let max = max.max(4);
    if pts.len() <= max {
        return pts.to_vec();
    }
    let buckets = (max - 2) / 2;
    let inner = &pts[1..pts.len() - 1];
    let size = inner.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    out.push(pts[0]);
    for chunk in inner.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, q) in chunk.iter().enumerate() {
            if q.1 < chunk[lo].1 {
                lo = i;
            }
            if q.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

/// `(k ts, v_k)` for the finite values, decimated.
pub(super) fn time_series(values: impl Iterator<Item = f64>, ts: f64) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = values
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, v)| (k as f64 * ts, v))
        .collect();
    decimate_minmax(&pts, MAX_POINTS)
}

/// The finite positions, decimated.
pub(super) fn path(positions: &[Vec3]) -> Vec<Vec3> {
    let pts: Vec<Vec3> = positions.iter().copied().filter(finite3).collect();
    decimate_stride(&pts, MAX_POINTS)
}

pub(super) fn first_finite(positions: &[Vec3]) -> Option<Vec3> {
    positions.iter().copied().find(finite3)
}

pub(super) fn last_finite(positions: &[Vec3]) -> Option<Vec3> {
    positions.iter().rev().copied().find(finite3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_ends_extremes_and_the_bound() {
        let pts: Vec<(f64, f64)> = (0..4200)
            .map(|k| (k as f64, ((k * 7919) % 1000) as f64))
            .collect();
        let d = decimate_minmax(&pts, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS);
        assert_eq!(d[0], pts[0]);
        assert_eq!(d[d.len() - 1], pts[4199]);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!(d.iter().any(|p| p.1 == max));
        for n in [0, 1, 2, 3, 1500, 1501, 2999, 4200] {
            let v: Vec<usize> = (0..n).collect();
            let s = decimate_stride(&v, MAX_POINTS);
            assert!(s.len() <= MAX_POINTS);
            assert_eq!(s.last(), v.last());
            let q: Vec<(f64, f64)> = (0..n).map(|k| (k as f64, 0.0)).collect();
            assert!(decimate_minmax(&q, MAX_POINTS).len() <= MAX_POINTS);
        }
    }
}
