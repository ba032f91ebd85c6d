//! Two-dimensional slices of the regions, for figures: each region's polyhedron cut at fixed
//! values of every entry of (x, u) but two, as a convex polygon (the plot box clipped by each
//! half-plane in turn, Sutherland-Hodgman).

use super::Pwa;

/// A region's part of the slice.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Index of the region in [`Pwa::regions`].
    pub region: usize,
    /// Vertices in order (counter-clockwise when the box is), at least three.
    pub points: Vec<(f64, f64)>,
}

/// Keep the part of the convex polygon `poly` where `a p + b q <= c`.
pub fn clip(poly: &[(f64, f64)], a: f64, b: f64, c: f64) -> Vec<(f64, f64)> {
    let side = |p: (f64, f64)| a * p.0 + b * p.1 - c;
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let p = poly[i];
        let q = poly[(i + 1) % poly.len()];
        let (sp, sq) = (side(p), side(q));
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
            let t = sp / (sp - sq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    out
}

/// Area of a simple polygon (absolute value of the shoelace sum).
pub fn area(poly: &[(f64, f64)]) -> f64 {
    let n = poly.len();
    let s: f64 = (0..n)
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum();
    0.5 * s.abs()
}

/// The slice of every well-posed region through `at` (values of every entry of `[x; u]`; the
/// two `axes` entries are ignored) over the box `range` of the two axes. Regions that the
/// slice misses, or cuts in less than `1e-9` of the box's area, are left out.
pub fn polygons(pwa: &Pwa, axes: [usize; 2], at: &[f64], range: [(f64, f64); 2]) -> Vec<Polygon> {
    let [(x0, x1), (y0, y1)] = range;
    let rect = vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    let min_area = 1e-9 * area(&rect);
    let mut out = Vec::new();
    for (ri, r) in pwa.regions.iter().enumerate() {
        if r.maps.is_none() || at.len() != r.h.ncols {
            continue;
        }
        let mut poly = rect.clone();
        for i in 0..r.h.nrows {
            let row = r.h.row(i);
            let rest: f64 = (0..row.len())
                .filter(|j| !axes.contains(j))
                .map(|j| row[j] * at[j])
                .sum();
            let (a, b, c) = (row[axes[0]], row[axes[1]], r.k[i] - rest);
            if a == 0.0 && b == 0.0 {
                if c < -1e-9 * (1.0 + r.k[i].abs()) {
                    poly.clear();
                }
            } else {
                poly = clip(&poly, a, b, c);
            }
            if poly.len() < 3 {
                poly.clear();
                break;
            }
        }
        if poly.len() >= 3 && area(&poly) > min_area {
            out.push(Polygon {
                region: ri,
                points: poly,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_square() {
        let sq = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(area(&sq), 1.0);
        let half = clip(&sq, 1.0, 0.0, 0.5); // x <= 0.5
        assert!((area(&half) - 0.5).abs() < 1e-15);
        let tri = clip(&sq, 1.0, 1.0, 1.0); // x + y <= 1
        assert!((area(&tri) - 0.5).abs() < 1e-15);
        assert!(clip(&sq, 1.0, 0.0, -1.0).is_empty());
        assert_eq!(clip(&sq, 1.0, 0.0, 2.0), sq);
    }
}
