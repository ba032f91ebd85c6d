//! Geometry of the drawn scene: obstacle polytopes as solids (vertices, faces, edges), planar
//! convex hulls, and the bounds of the scene.

use super::MissionPlot;
use crate::scenario::{Polytope, Vec3};

pub(super) fn finite3(p: &Vec3) -> bool {
    p.iter().all(|v| v.is_finite())
}

pub(super) fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(super) fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(super) fn unit(a: &Vec3) -> Vec3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0; 3]
    }
}

/// One face of a solid: its vertices in cyclic order and its outward unit normal.
pub(super) struct Face {
    pub(super) idx: Vec<usize>,
    pub(super) normal: Vec3,
}

/// A bounded polytope as vertices, faces and edges (vertex pairs on two common faces).
pub(super) struct Solid {
    pub(super) verts: Vec<Vec3>,
    pub(super) faces: Vec<Face>,
    /// `(vertex, vertex, face, face)`.
    pub(super) edges: Vec<(usize, usize, usize, usize)>,
}

pub(super) fn solid(p: &Polytope) -> Option<Solid> {
    if p.a.len() != p.b.len() || p.a.len() < 4 {
        return None;
    }
    if !p.a.iter().all(finite3) || !p.b.iter().all(|b| b.is_finite()) {
        return None;
    }
    let verts = p.vertices();
    if verts.len() < 4 {
        return None;
    }
    let scale = 1.0
        + verts
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()));
    let mut faces: Vec<Face> = Vec::new();
    for (row, b) in p.a.iter().zip(&p.b) {
        let norm = dot(row, row).sqrt();
        if norm <= 0.0 {
            continue;
        }
        let tol = 1e-7 * scale * norm;
        let mut idx: Vec<usize> = (0..verts.len())
            .filter(|&i| (dot(row, &verts[i]) - b).abs() <= tol)
            .collect();
        if idx.len() < 3 {
            continue;
        }
        let n = unit(row);
        let mut m = [0.0; 3];
        for &i in &idx {
            for c in 0..3 {
                m[c] += verts[i][c] / idx.len() as f64;
            }
        }
        let e = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
            [1.0, 0.0, 0.0]
        } else if n[1].abs() <= n[2].abs() {
            [0.0, 1.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        let u = unit(&cross(&n, &e));
        let w = cross(&n, &u);
        let angle = |i: usize| {
            let d = [verts[i][0] - m[0], verts[i][1] - m[1], verts[i][2] - m[2]];
            dot(&d, &w).atan2(dot(&d, &u))
        };
        idx.sort_by(|&i, &j| angle(i).total_cmp(&angle(j)));
        let mut key = idx.clone();
        key.sort_unstable();
        if faces.iter().any(|f| {
            let mut k2 = f.idx.clone();
            k2.sort_unstable();
            k2 == key
        }) {
            continue; // a repeated or redundant row
        }
        faces.push(Face { idx, normal: n });
    }
    if faces.len() < 4 {
        return None;
    }
    let mut edges = Vec::new();
    for i in 0..verts.len() {
        for j in i + 1..verts.len() {
            let shared: Vec<usize> = (0..faces.len())
                .filter(|&f| faces[f].idx.contains(&i) && faces[f].idx.contains(&j))
                .collect();
            if shared.len() >= 2 {
                edges.push((i, j, shared[0], shared[1]));
            }
        }
    }
    Some(Solid {
        verts,
        faces,
        edges,
    })
}

/// Convex hull of points in the plane (counter-clockwise, no repeated first point).
pub(super) fn convex_hull(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Per axis `(lo, hi)` of the positions, the target and the obstacle vertices.
pub(super) fn scene_bounds(p: &MissionPlot, solids: &[Solid]) -> Option<[(f64, f64); 3]> {
    let mut b = [(f64::INFINITY, f64::NEG_INFINITY); 3];
    let mut any = false;
    let mut add = |q: &Vec3| {
        if finite3(q) {
            any = true;
            for c in 0..3 {
                b[c].0 = b[c].0.min(q[c]);
                b[c].1 = b[c].1.max(q[c]);
            }
        }
    };
    for v in &p.vehicles {
        v.positions.iter().for_each(&mut add);
    }
    add(&p.target);
    for s in solids {
        s.verts.iter().for_each(&mut add);
    }
    if !any {
        return None;
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn solids_have_the_faces_and_edges_of_their_polytope() {
        let t = Scenario::default().tetrahedron.polytope();
        let s = solid(&t).unwrap();
        assert_eq!((s.verts.len(), s.faces.len(), s.edges.len()), (4, 4, 6));
        let cube = Polytope {
            a: vec![
                [1.0, 0.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0],
                [0.0, 0.0, 1.0], // repeated row
            ],
            b: vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        };
        let s = solid(&cube).unwrap();
        assert_eq!((s.verts.len(), s.faces.len(), s.edges.len()), (8, 6, 12));
        assert!(s.faces.iter().all(|f| f.idx.len() == 4));
        let half_space = Polytope {
            a: vec![[0.0, 0.0, 1.0]],
            b: vec![1.0],
        };
        assert!(solid(&half_space).is_none());
        let bad = Polytope {
            a: t.a.clone(),
            b: vec![0.0],
        };
        assert!(solid(&bad).is_none());
        let hull = convex_hull(&[(0.0, 0.0), (1.0, 0.0), (0.5, 0.2), (1.0, 1.0), (0.0, 1.0)]);
        assert_eq!(hull.len(), 4);
    }
}
