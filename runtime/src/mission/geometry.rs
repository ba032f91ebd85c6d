//! Distances and penetration depths against convex polytopes `{ p : a p <= b }` in 3-D (the
//! obstacles, safety areas and vehicle shapes of the scenario).
//!
//! [`PolytopeGeometry`] is built once per polytope (unit face normals, the vertices, each face's
//! polygon fan-triangulated) and then answers [`distance`](PolytopeGeometry::distance),
//! [`closest_point`](PolytopeGeometry::closest_point),
//! [`penetration`](PolytopeGeometry::penetration) and
//! [`segment_penetration`](PolytopeGeometry::segment_penetration) without allocating. The free
//! functions [`penetration`], [`segment_penetration`] and [`distance`] do the same on a bare
//! [`Polytope`] (the first two without allocating; `distance` builds the geometry each call).
//!
//! Everything is exact up to floating-point rounding:
//! - penetration depth of a point: `max(0, min_j (b_j - a_j p) / |a_j|)`, the Euclidean distance
//!   from an inside point to the boundary (0 outside and on the boundary);
//! - along a segment the depth is a concave piecewise-linear function of the parameter, so its
//!   maximum lies at an end or where two faces' terms cross;
//! - distance from an outside point: the nearest point of a convex polytope lies on a face `j`
//!   that the point sees (`a_j p > b_j`; from the optimality conditions, `p - q` is a non-negative
//!   combination of the normals active at `q`, and one of them has a positive product with
//!   `p - q`), so the distance is the minimum over the seen faces of the distance to the face's
//!   polygon (the convex hull of the vertices on it), computed triangle by triangle.
#![warn(missing_docs)]

use crate::scenario::{Polytope, Vec3};

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add_scaled(a: &Vec3, s: f64, d: &Vec3) -> Vec3 {
    [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]]
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: &Vec3) -> f64 {
    dot(a, a).sqrt()
}

fn dist2(a: &Vec3, b: &Vec3) -> f64 {
    let d = sub(a, b);
    dot(&d, &d)
}

/// Penetration depth of `p` in `poly`: `min_j (b_j - a_j p) / |a_j|` when `p` is inside, `0` when
/// it is outside or on the boundary. Rows of `a` that are zero are trivially satisfied (`b_j >= 0`,
/// ignored) or make the polytope empty (`b_j < 0`, depth 0). A polytope without non-zero rows is
/// the whole space: the depth is `+inf`. Does not allocate.
pub fn penetration(poly: &Polytope, p: &Vec3) -> f64 {
    let mut depth = f64::INFINITY;
    for (a, b) in poly.a.iter().zip(&poly.b) {
        let n = norm(a);
        if n == 0.0 {
            if *b < 0.0 {
                return 0.0;
            }
            continue;
        }
        depth = depth.min((b - dot(a, p)) / n);
        if depth <= 0.0 {
            return 0.0;
        }
    }
    depth
}

/// The exact maximum of [`penetration`] over the segment from `p0` to `p1` (how deep the segment
/// cuts into `poly`; 0 when it stays outside or only touches the boundary). Does not allocate;
/// `O(m^3)` for `m` faces (`m = 4` for a tetrahedron).
pub fn segment_penetration(poly: &Polytope, p0: &Vec3, p1: &Vec3) -> f64 {
    let d = sub(p1, p0);
    // depth(t) = min_j (alpha_j + beta_j t), rows normalised; zero rows handled as in `penetration`
    let term = |j: usize| -> Option<(f64, f64)> {
        let a = &poly.a[j];
        let n = norm(a);
        if n == 0.0 {
            None
        } else {
            Some(((poly.b[j] - dot(a, p0)) / n, -dot(a, &d) / n))
        }
    };
    let m = poly.a.len().min(poly.b.len());
    if (0..m).any(|j| norm(&poly.a[j]) == 0.0 && poly.b[j] < 0.0) {
        return 0.0;
    }
    let depth_at = |t: f64| -> f64 {
        (0..m)
            .filter_map(term)
            .map(|(al, be)| al + be * t)
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = depth_at(0.0).max(depth_at(1.0));
    for i in 0..m {
        let Some((ai, bi)) = term(i) else { continue };
        for j in i + 1..m {
            let Some((aj, bj)) = term(j) else { continue };
            if bi != bj {
                let t = (aj - ai) / (bi - bj);
                if t > 0.0 && t < 1.0 {
                    best = best.max(depth_at(t));
                }
            }
        }
    }
    best.max(0.0)
}

/// Euclidean distance from `p` to `poly` (0 inside or on the boundary). Builds a
/// [`PolytopeGeometry`] on every call: when the same polytope is asked many times build that once
/// instead. `NaN` when the polytope is empty or unbounded and `p` is not inside it.
pub fn distance(poly: &Polytope, p: &Vec3) -> f64 {
    if poly.max_face_value(p) <= 0.0 {
        return 0.0;
    }
    PolytopeGeometry::new(poly).map_or(f64::NAN, |g| g.distance(p))
}

/// One triangle of a face polygon (possibly degenerate: a segment or a point).
#[derive(Debug, Clone)]
struct Triangle {
    a: Vec3,
    b: Vec3,
    c: Vec3,
    /// Zero (or negligible) area: the closest point is sought on the three sides.
    degenerate: bool,
}

impl Triangle {
    fn new(a: Vec3, b: Vec3, c: Vec3) -> Triangle {
        let ab = sub(&b, &a);
        let ac = sub(&c, &a);
        let cr = cross(&ab, &ac);
        let scale = dot(&ab, &ab) * dot(&ac, &ac);
        let degenerate = dot(&cr, &cr) <= 1e-20 * scale;
        Triangle {
            a,
            b,
            c,
            degenerate,
        }
    }

    /// The point of the triangle nearest to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
    fn closest(&self, p: &Vec3) -> Vec3 {
        let (a, b, c) = (&self.a, &self.b, &self.c);
        if self.degenerate {
            let mut best = closest_on_segment(p, a, b);
            for q in [closest_on_segment(p, b, c), closest_on_segment(p, c, a)] {
                if dist2(&q, p) < dist2(&best, p) {
                    best = q;
                }
            }
            return best;
        }
        let ab = sub(b, a);
        let ac = sub(c, a);
        let ap = sub(p, a);
        let d1 = dot(&ab, &ap);
        let d2 = dot(&ac, &ap);
        if d1 <= 0.0 && d2 <= 0.0 {
            return *a;
        }
        let bp = sub(p, b);
        let d3 = dot(&ab, &bp);
        let d4 = dot(&ac, &bp);
        if d3 >= 0.0 && d4 <= d3 {
            return *b;
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            return add_scaled(a, d1 / (d1 - d3), &ab);
        }
        let cp = sub(p, c);
        let d5 = dot(&ab, &cp);
        let d6 = dot(&ac, &cp);
        if d6 >= 0.0 && d5 <= d6 {
            return *c;
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            return add_scaled(a, d2 / (d2 - d6), &ac);
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            return add_scaled(b, w, &sub(c, b));
        }
        let denom = 1.0 / (va + vb + vc);
        let v = vb * denom;
        let w = vc * denom;
        add_scaled(&add_scaled(a, v, &ab), w, &ac)
    }
}

/// The point of the segment `[a, b]` nearest to `p` (a point when `a = b`).
fn closest_on_segment(p: &Vec3, a: &Vec3, b: &Vec3) -> Vec3 {
    let ab = sub(b, a);
    let l2 = dot(&ab, &ab);
    if l2 == 0.0 {
        return *a;
    }
    let t = (dot(&sub(p, a), &ab) / l2).clamp(0.0, 1.0);
    add_scaled(a, t, &ab)
}

/// A bounded, non-empty polytope prepared for repeated distance and penetration queries.
///
/// Built once from a [`Polytope`] (`O(m^3)` for `m` faces); every query then runs without
/// allocating: `O(m)` for the penetration, `O(m^3)` for a segment's penetration and
/// `O(triangles)` for the distance. Lower-dimensional polytopes (a flat polygon, a segment) are
/// handled too.
#[derive(Debug, Clone)]
pub struct PolytopeGeometry {
    /// Unit face normals (zero rows of the input dropped).
    normals: Vec<Vec3>,
    /// Offsets `b_j / |a_j|` of the unit normals.
    offsets: Vec<f64>,
    /// Per face, the range of its triangles in `triangles` (empty when the face's plane does
    /// not touch the polytope).
    face_triangles: Vec<std::ops::Range<usize>>,
    triangles: Vec<Triangle>,
    vertices: Vec<Vec3>,
}

impl PolytopeGeometry {
    /// Prepare `poly`; `None` when it is empty or unbounded (or a row is not finite).
    pub fn new(poly: &Polytope) -> Option<PolytopeGeometry> {
        let mut normals = Vec::with_capacity(poly.a.len());
        let mut offsets = Vec::with_capacity(poly.a.len());
        for (a, b) in poly.a.iter().zip(&poly.b) {
            if !(a.iter().all(|x| x.is_finite()) && b.is_finite()) {
                return None;
            }
            let n = norm(a);
            if n == 0.0 {
                if *b < 0.0 {
                    return None; // 0 <= b < 0: empty
                }
                continue; // 0 <= b: every point
            }
            normals.push([a[0] / n, a[1] / n, a[2] / n]);
            offsets.push(b / n);
        }
        let unit = Polytope {
            a: normals.clone(),
            b: offsets.clone(),
        };
        let vertices = unit.vertices();
        if vertices.is_empty() {
            return None; // empty, or without vertices (a slab, a half-space): unbounded
        }
        // bounded iff the recession cone { d : a d <= 0 } is {0}: its part in the unit box is
        // a polytope whose vertices are all 0 then (and which has a non-zero vertex otherwise)
        let mut cone = Polytope {
            a: normals.clone(),
            b: vec![0.0; normals.len()],
        };
        for k in 0..3 {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            cone.a.push(e);
            cone.b.push(1.0);
            e[k] = -1.0;
            cone.a.push(e);
            cone.b.push(1.0);
        }
        if cone
            .vertices()
            .iter()
            .any(|v| v.iter().any(|x| x.abs() > 1e-9))
        {
            return None;
        }
        let mut triangles = Vec::new();
        let mut face_triangles = Vec::with_capacity(normals.len());
        for (n, c) in normals.iter().zip(&offsets) {
            let start = triangles.len();
            let mut on: Vec<Vec3> = vertices
                .iter()
                .filter(|v| {
                    let scale = 1.0 + v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    (dot(n, v) - c).abs() <= 1e-9 * scale
                })
                .copied()
                .collect();
            match on.len() {
                0 => {}
                1 => triangles.push(Triangle::new(on[0], on[0], on[0])),
                2 => triangles.push(Triangle::new(on[0], on[1], on[1])),
                len => {
                    // sort by angle around the centroid in the face's plane, then fan
                    let g = on
                        .iter()
                        .fold([0.0; 3], |s, v| add_scaled(&s, 1.0 / len as f64, v));
                    let seed = if n[0].abs() < 0.9 {
                        [1.0, 0.0, 0.0]
                    } else {
                        [0.0, 1.0, 0.0]
                    };
                    let u = cross(n, &seed);
                    let w = cross(n, &u);
                    on.sort_by(|p, q| {
                        let (dp, dq) = (sub(p, &g), sub(q, &g));
                        let ap = dot(&dp, &w).atan2(dot(&dp, &u));
                        let aq = dot(&dq, &w).atan2(dot(&dq, &u));
                        ap.total_cmp(&aq)
                    });
                    for i in 1..len - 1 {
                        triangles.push(Triangle::new(on[0], on[i], on[i + 1]));
                    }
                }
            }
            face_triangles.push(start..triangles.len());
        }
        Some(PolytopeGeometry {
            normals,
            offsets,
            face_triangles,
            triangles,
            vertices,
        })
    }

    /// The vertices (as [`Polytope::vertices`] of the normalised rows).
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// Number of faces kept (non-zero rows of the input, redundant ones included).
    pub fn face_count(&self) -> usize {
        self.normals.len()
    }

    /// Penetration depth of `p`: the distance from an inside point to the boundary,
    /// `min_j (b_j - a_j p) / |a_j|`; 0 outside or on the boundary.
    pub fn penetration(&self, p: &Vec3) -> f64 {
        let mut depth = f64::INFINITY;
        for (n, c) in self.normals.iter().zip(&self.offsets) {
            depth = depth.min(c - dot(n, p));
            if depth <= 0.0 {
                return 0.0;
            }
        }
        depth
    }

    /// The exact maximum of [`penetration`](Self::penetration) along the segment `p0`-`p1`.
    pub fn segment_penetration(&self, p0: &Vec3, p1: &Vec3) -> f64 {
        let d = sub(p1, p0);
        let m = self.normals.len();
        let term = |j: usize| {
            let n = &self.normals[j];
            (self.offsets[j] - dot(n, p0), -dot(n, &d))
        };
        let depth_at = |t: f64| -> f64 {
            (0..m)
                .map(term)
                .map(|(al, be)| al + be * t)
                .fold(f64::INFINITY, f64::min)
        };
        let mut best = depth_at(0.0).max(depth_at(1.0));
        for i in 0..m {
            let (ai, bi) = term(i);
            for j in i + 1..m {
                let (aj, bj) = term(j);
                if bi != bj {
                    let t = (aj - ai) / (bi - bj);
                    if t > 0.0 && t < 1.0 {
                        best = best.max(depth_at(t));
                    }
                }
            }
        }
        best.max(0.0)
    }

    /// The point of the polytope nearest to `p` (`p` itself when inside).
    pub fn closest_point(&self, p: &Vec3) -> Vec3 {
        let mut best = *p;
        let mut best_d2 = f64::INFINITY;
        for (j, (n, c)) in self.normals.iter().zip(&self.offsets).enumerate() {
            if dot(n, p) > *c {
                for t in &self.triangles[self.face_triangles[j].clone()] {
                    let q = t.closest(p);
                    let d2 = dist2(&q, p);
                    if d2 < best_d2 {
                        best_d2 = d2;
                        best = q;
                    }
                }
            }
        }
        if best_d2 == f64::INFINITY
            && self
                .normals
                .iter()
                .zip(&self.offsets)
                .any(|(n, c)| dot(n, p) > *c)
        {
            for t in &self.triangles {
                let q = t.closest(p);
                let d2 = dist2(&q, p);
                if d2 < best_d2 {
                    best_d2 = d2;
                    best = q;
                }
            }
        }
        best
    }

    /// Euclidean distance from `p` to the polytope (0 inside or on the boundary).
    pub fn distance(&self, p: &Vec3) -> f64 {
        let mut best_d2 = f64::INFINITY;
        let mut outside = false;
        for (j, (n, c)) in self.normals.iter().zip(&self.offsets).enumerate() {
            if dot(n, p) > *c {
                outside = true;
                for t in &self.triangles[self.face_triangles[j].clone()] {
                    best_d2 = best_d2.min(dist2(&t.closest(p), p));
                }
            }
        }
        if !outside {
            return 0.0;
        }
        if best_d2 == f64::INFINITY {
            // not reached in exact arithmetic (a seen face always holds the nearest point)
            for t in &self.triangles {
                best_d2 = best_d2.min(dist2(&t.closest(p), p));
            }
        }
        best_d2.sqrt()
    }

    /// Distance outside, minus the penetration depth inside: `distance(p) - penetration(p)`.
    pub fn signed_distance(&self, p: &Vec3) -> f64 {
        let d = self.distance(p);
        if d > 0.0 {
            d
        } else {
            -self.penetration(p)
        }
    }
}
