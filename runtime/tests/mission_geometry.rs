//! Distances and penetration depths of `mission::geometry` against brute force: dense samples of
//! the surfaces (from independently written vertex and face lists), the projection's optimality
//! certificate, Dykstra's alternating projections, and dense samples of segments.

use rayon::prelude::*;
use runtime::mission::geometry::{distance, penetration, segment_penetration, PolytopeGeometry};
use runtime::scenario::{Polytope, Vec3};

/// xorshift64*: a small deterministic generator (no dependency on a rand version).
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    fn point(&mut self, lo: &Vec3, hi: &Vec3) -> Vec3 {
        [0, 1, 2].map(|k| self.uniform(lo[k], hi[k]))
    }
}

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: &Vec3) -> f64 {
    dot(a, a).sqrt()
}
fn dist(a: &Vec3, b: &Vec3) -> f64 {
    norm(&sub(a, b))
}
fn unit(a: &Vec3) -> Vec3 {
    let n = norm(a);
    a.map(|x| x / n)
}

/// The reference tetrahedron T0 of the spec.
fn t0() -> Polytope {
    Polytope {
        a: vec![
            [0.0, 0.0, -1.0],
            [0.0, -3.0, 1.0],
            [-3.0, 0.0, 1.0],
            [1.0, 1.0, 1.0 / 3.0],
        ],
        b: vec![0.0, 0.0, 0.0, 2.5],
    }
}

/// T0's vertices, written out (not computed from the H-form).
fn t0_vertices() -> Vec<Vec3> {
    vec![
        [0.0, 0.0, 0.0],
        [2.5, 0.0, 0.0],
        [0.0, 2.5, 0.0],
        [5.0 / 6.0, 5.0 / 6.0, 2.5],
    ]
}

/// `q + T0 / k` as H-form and its faces as triangles (every triple of the vertices).
fn tetra(k: f64, q: &Vec3) -> (Polytope, Vec<[Vec3; 3]>) {
    let poly = t0().scaled_translated(k, q);
    let v: Vec<Vec3> = t0_vertices()
        .iter()
        .map(|v| [0, 1, 2].map(|c| q[c] + v[c] / k))
        .collect();
    let tris = vec![
        [v[0], v[1], v[2]],
        [v[0], v[1], v[3]],
        [v[0], v[2], v[3]],
        [v[1], v[2], v[3]],
    ];
    (poly, tris)
}

/// The box `[lo, hi]` as H-form and its six faces as two triangles each.
fn cuboid(lo: Vec3, hi: Vec3) -> (Polytope, Vec<[Vec3; 3]>) {
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        a.push(e);
        b.push(hi[k]);
        e[k] = -1.0;
        a.push(e);
        b.push(-lo[k]);
    }
    let corner = |i: usize, j: usize, l: usize| {
        [
            if i == 0 { lo[0] } else { hi[0] },
            if j == 0 { lo[1] } else { hi[1] },
            if l == 0 { lo[2] } else { hi[2] },
        ]
    };
    let mut tris = Vec::new();
    for s in 0..2 {
        // x = const, y = const, z = const faces
        let fx = [
            corner(s, 0, 0),
            corner(s, 1, 0),
            corner(s, 1, 1),
            corner(s, 0, 1),
        ];
        let fy = [
            corner(0, s, 0),
            corner(1, s, 0),
            corner(1, s, 1),
            corner(0, s, 1),
        ];
        let fz = [
            corner(0, 0, s),
            corner(1, 0, s),
            corner(1, 1, s),
            corner(0, 1, s),
        ];
        for f in [fx, fy, fz] {
            tris.push([f[0], f[1], f[2]]);
            tris.push([f[0], f[2], f[3]]);
        }
    }
    (Polytope { a, b }, tris)
}

/// Points on the triangles on a barycentric grid of `n` steps per side, and the grid's covering
/// radius bound (the longest side over `n`).
fn surface_samples(tris: &[[Vec3; 3]], n: usize) -> (Vec<Vec3>, f64) {
    let mut pts = Vec::new();
    let mut h = 0.0f64;
    for t in tris {
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            h = h.max(dist(&t[a], &t[b]) / n as f64);
        }
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let w = 1.0 - u - v;
                pts.push([0, 1, 2].map(|c| w * t[0][c] + u * t[1][c] + v * t[2][c]));
            }
        }
    }
    (pts, h)
}

fn brute_min(pts: &[Vec3], p: &Vec3) -> f64 {
    pts.iter().map(|q| dist(q, p)).fold(f64::INFINITY, f64::min)
}

/// Check `q = closest_point(p)`: `q` in the polytope and `(p - q) . (v - q) <= 0` at every
/// vertex `v` (the variational inequality of the projection onto a convex set, linear in `v`).
fn assert_projection(g: &PolytopeGeometry, poly: &Polytope, p: &Vec3) {
    let q = g.closest_point(p);
    let scale = 1.0 + norm(p);
    assert!(poly.max_face_value(&q) <= 1e-9 * scale, "{p:?} -> {q:?}");
    let r = sub(p, &q);
    for v in g.vertices() {
        let s = dot(&r, &sub(v, &q));
        assert!(
            s <= 1e-9 * scale * scale,
            "{p:?} -> {q:?}: vertex {v:?} gives {s}"
        );
    }
    let d = g.distance(p);
    assert!((d - norm(&r)).abs() <= 1e-12 * scale, "{d} vs {}", norm(&r));
}

/// Dykstra's alternating projections onto the half-spaces: the exact projection in the limit.
fn dykstra(poly: &Polytope, p: &Vec3, iters: usize) -> Vec3 {
    let mut x = *p;
    let mut inc = vec![[0.0; 3]; poly.a.len()];
    for _ in 0..iters {
        for ((a, b), inc) in poly.a.iter().zip(&poly.b).zip(inc.iter_mut()) {
            let y = [0, 1, 2].map(|c| x[c] + inc[c]);
            let viol = dot(a, &y) - b;
            let xn = if viol > 0.0 {
                let s = viol / dot(a, a);
                [0, 1, 2].map(|c| y[c] - s * a[c])
            } else {
                y
            };
            *inc = sub(&y, &xn);
            x = xn;
        }
    }
    x
}

fn test_against_surface(poly: &Polytope, tris: &[[Vec3; 3]], seed: u64) {
    let g = PolytopeGeometry::new(poly).expect("bounded");
    let (pts, h) = surface_samples(tris, 80);
    let vs = g.vertices();
    let lo = [0, 1, 2].map(|c| vs.iter().map(|v| v[c]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1, 2].map(|c| vs.iter().map(|v| v[c]).fold(f64::NEG_INFINITY, f64::max));
    let (far_lo, far_hi) = (lo.map(|x| x - 2.0), hi.map(|x| x + 2.0));
    let mut rng = Rng(seed);
    let (mut inside, mut outside) = (0, 0);
    for k in 0..400 {
        // half in the bounding box (many inside), half around it
        let p = if k % 2 == 0 {
            rng.point(&lo, &hi)
        } else {
            rng.point(&far_lo, &far_hi)
        };
        let brute = brute_min(&pts, &p);
        if poly.max_face_value(&p) > 0.0 {
            outside += 1;
            let d = g.distance(&p);
            assert!(d <= brute + 1e-9, "{p:?}: {d} > brute {brute}");
            assert!(brute - d <= h, "{p:?}: {d} vs brute {brute} (h = {h})");
            assert_eq!(g.penetration(&p), 0.0);
            assert_projection(&g, poly, &p);
        } else {
            inside += 1;
            assert_eq!(g.distance(&p), 0.0);
            assert_eq!(g.closest_point(&p), p);
            // inside, the penetration is the distance to the boundary
            let e = g.penetration(&p);
            assert!(e <= brute + 1e-9, "{p:?}: {e} > brute {brute}");
            assert!(brute - e <= h, "{p:?}: {e} vs brute {brute}");
        }
        // the free functions agree
        assert!((distance(poly, &p) - g.distance(&p)).abs() <= 1e-12);
        assert!((penetration(poly, &p) - g.penetration(&p)).abs() <= 1e-12);
    }
    assert!(
        inside > 20 && outside > 100,
        "{inside} inside, {outside} outside"
    );
}

#[test]
fn geometry_distance_matches_surface_sampling_on_tetrahedra() {
    test_against_surface(&t0(), &tetra(1.0, &[0.0; 3]).1, 1);
    for (i, (k, q)) in [
        (0.5, [6.0, 4.6, 0.0]),
        (5.0 / 11.0, [11.5, 12.9, 1.0]),
        (5.0 / 16.0, [19.0, 17.6, 1.6]),
        (2.0, [-3.0, 1.0, -0.5]),
    ]
    .into_iter()
    .enumerate()
    {
        let (poly, tris) = tetra(k, &q);
        test_against_surface(&poly, &tris, 7 + i as u64);
    }
}

#[test]
fn geometry_distance_matches_surface_sampling_on_a_box() {
    let (poly, tris) = cuboid([-1.0, 0.0, 3.0], [2.0, 1.0, 5.0]);
    test_against_surface(&poly, &tris, 3);
    // and the exact closed form of a box
    let g = PolytopeGeometry::new(&poly).unwrap();
    let mut rng = Rng(99);
    for _ in 0..2000 {
        let p = rng.point(&[-4.0, -3.0, 0.0], &[5.0, 4.0, 8.0]);
        let lo = [-1.0, 0.0, 3.0];
        let hi = [2.0, 1.0, 5.0];
        let out: Vec3 = [0, 1, 2].map(|c| (lo[c] - p[c]).max(0.0).max(p[c] - hi[c]));
        assert!((g.distance(&p) - norm(&out)).abs() < 1e-12, "{p:?}");
        let depth = (0..3)
            .map(|c| (p[c] - lo[c]).min(hi[c] - p[c]))
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        assert!((g.penetration(&p) - depth).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn geometry_projection_onto_a_face_an_edge_and_a_vertex() {
    let poly = t0();
    let g = PolytopeGeometry::new(&poly).unwrap();
    let n: Vec<Vec3> = poly.a.iter().map(unit).collect();
    let add = |p: &Vec3, s: f64, d: &Vec3| [0, 1, 2].map(|c| p[c] + s * d[c]);
    // vertex: the apex, pushed out along the sum of its three faces' normals
    let apex = [5.0 / 6.0, 5.0 / 6.0, 2.5];
    let dir = unit(&[0, 1, 2].map(|c| n[1][c] + n[2][c] + n[3][c]));
    let p = add(&apex, 0.7, &dir);
    assert!(dist(&g.closest_point(&p), &apex) < 1e-12);
    assert!((g.distance(&p) - 0.7).abs() < 1e-12);
    // vertex: the origin, along the sum of faces 0, 1, 2 (the far side of three faces)
    let dir = unit(&[0, 1, 2].map(|c| n[0][c] + n[1][c] + n[2][c]));
    let p = add(&[0.0; 3], 1.3, &dir);
    assert!(dist(&g.closest_point(&p), &[0.0; 3]) < 1e-12);
    assert!((g.distance(&p) - 1.3).abs() < 1e-12);
    // edge (0,0,0)-(2.5,0,0) between faces 0 and 1, at a quarter of its length
    let m = [0.625, 0.0, 0.0];
    let dir = unit(&[0, 1, 2].map(|c| n[0][c] + 0.3 * n[1][c]));
    let p = add(&m, 0.5, &dir);
    assert!(
        dist(&g.closest_point(&p), &m) < 1e-12,
        "{:?}",
        g.closest_point(&p)
    );
    assert!((g.distance(&p) - 0.5).abs() < 1e-12);
    // face 3 (x + y + z/3 = 5/2) at its centroid
    let c = [(2.5 + 5.0 / 6.0) / 3.0, (2.5 + 5.0 / 6.0) / 3.0, 2.5 / 3.0];
    let p = add(&c, 0.9, &n[3]);
    assert!(dist(&g.closest_point(&p), &c) < 1e-12);
    assert!((g.distance(&p) - 0.9).abs() < 1e-12);
    // a point that sees two faces but projects onto a vertex of a third
    let p = [-1.0, -1.0, -1.0];
    assert!((g.distance(&p) - 3f64.sqrt()).abs() < 1e-12);
    // on the boundary
    assert_eq!(g.distance(&[1.0, 1.0, 0.0]), 0.0);
    assert_eq!(g.penetration(&[1.0, 1.0, 0.0]), 0.0);
}

/// `lo <= p <= hi` cut by a few random half-spaces through points near the centre: faces with
/// 3 to 8 vertices, and a few redundant rows.
fn random_polytope(rng: &mut Rng) -> Polytope {
    let (mut poly, _) = cuboid([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
    for _ in 0..6 {
        let n = unit(&rng.point(&[-1.0; 3], &[1.0; 3]));
        let off = rng.uniform(0.3, 1.2);
        poly.a.push(n.map(|x| x * rng.uniform(0.5, 3.0)));
        let s = norm(poly.a.last().unwrap());
        poly.b.push(off * s);
    }
    // a redundant row and a duplicate
    poly.a.push([0.0, 0.0, 1.0]);
    poly.b.push(5.0);
    poly.a.push(poly.a[0].map(|x| 2.0 * x));
    poly.b.push(2.0 * poly.b[0]);
    poly
}

#[test]
fn geometry_random_polytopes_projection_certificate_and_dykstra() {
    let mut rng = Rng(2024);
    // drawn in order, checked in parallel (Dykstra's 20,000 iterations dominate)
    let cases: Vec<_> = (0..20)
        .map(|_| {
            let poly = random_polytope(&mut rng);
            let points: Vec<_> = (0..200).map(|_| rng.point(&[-3.0; 3], &[3.0; 3])).collect();
            (poly, points)
        })
        .collect();
    cases.par_iter().for_each(|(poly, points)| {
        let g = PolytopeGeometry::new(poly).expect("bounded");
        for (k, &p) in points.iter().enumerate() {
            if poly.max_face_value(&p) > 0.0 {
                assert_projection(&g, poly, &p);
                if k % 10 == 0 {
                    let q = dykstra(poly, &p, 20_000);
                    assert!(
                        (dist(&q, &p) - g.distance(&p)).abs() < 1e-7,
                        "{p:?}: dykstra {} vs {}",
                        dist(&q, &p),
                        g.distance(&p)
                    );
                }
            } else {
                assert_eq!(g.distance(&p), 0.0);
            }
        }
    });
}

#[test]
fn geometry_dykstra_on_the_reference_obstacles() {
    let mut rng = Rng(5);
    let (poly, _) = tetra(11.0 / 27.0, &[25.2, 26.7, 3.3]);
    let g = PolytopeGeometry::new(&poly).unwrap();
    for _ in 0..60 {
        let p = rng.point(&[20.0, 20.0, -3.0], &[35.0, 37.0, 12.0]);
        let q = dykstra(&poly, &p, 20_000);
        assert!((dist(&q, &p) - g.distance(&p)).abs() < 1e-7, "{p:?}");
    }
}

fn sampled_segment_max(g: &PolytopeGeometry, p0: &Vec3, p1: &Vec3, n: usize) -> f64 {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            g.penetration(&[0, 1, 2].map(|c| p0[c] + t * (p1[c] - p0[c])))
        })
        .fold(0.0, f64::max)
}

#[test]
fn geometry_segment_penetration_matches_dense_sampling() {
    let n = 10_000;
    let mut rng = Rng(11);
    let mut polys = vec![
        tetra(1.0, &[0.0; 3]).0,
        tetra(0.5, &[6.0, 4.6, 0.0]).0,
        cuboid([-1.0, 0.0, 3.0], [2.0, 1.0, 5.0]).0,
    ];
    polys.push(random_polytope(&mut rng));
    let mut cutting = 0;
    for poly in &polys {
        let g = PolytopeGeometry::new(poly).unwrap();
        let vs = g.vertices();
        let lo = [0, 1, 2].map(|c| vs.iter().map(|v| v[c]).fold(f64::INFINITY, f64::min) - 1.0);
        let hi = [0, 1, 2].map(|c| vs.iter().map(|v| v[c]).fold(f64::NEG_INFINITY, f64::max) + 1.0);
        for _ in 0..60 {
            let p0 = rng.point(&lo, &hi);
            let p1 = rng.point(&lo, &hi);
            let exact = g.segment_penetration(&p0, &p1);
            let sampled = sampled_segment_max(&g, &p0, &p1, n);
            // the depth is 1-Lipschitz: between samples it can rise by half a spacing
            let err = dist(&p0, &p1) / (2.0 * n as f64);
            assert!(
                exact >= sampled - 1e-9,
                "{p0:?} {p1:?}: {exact} < {sampled}"
            );
            assert!(
                exact - sampled <= 1e-9 + err,
                "{p0:?} {p1:?}: {exact} vs {sampled}"
            );
            assert!((segment_penetration(poly, &p0, &p1) - exact).abs() < 1e-12);
            if exact > 0.0 {
                cutting += 1;
            }
        }
    }
    assert!(cutting > 40, "{cutting} segments cut a polytope");
    // a segment through the centroid of T0 reaches its inradius there; one along a face, 0
    let g = PolytopeGeometry::new(&t0()).unwrap();
    let c = [(2.5 + 5.0 / 6.0) / 4.0, (2.5 + 5.0 / 6.0) / 4.0, 2.5 / 4.0];
    let through = g.segment_penetration(&[c[0], c[1], -5.0], &[c[0], c[1], 5.0]);
    assert!(
        (through - sampled_segment_max(&g, &[c[0], c[1], -5.0], &[c[0], c[1], 5.0], n)).abs()
            < 1e-3
    );
    assert_eq!(
        g.segment_penetration(&[-1.0, 1.0, 0.0], &[3.0, 1.0, 0.0]),
        0.0
    );
    // a degenerate segment is the point
    let p = [1.0, 1.0, 0.5];
    assert!((g.segment_penetration(&p, &p) - g.penetration(&p)).abs() < 1e-15);
}

#[test]
fn geometry_rejects_empty_and_unbounded_and_handles_flat_ones() {
    // a cone (T0 without its top face): unbounded
    let mut cone = t0();
    cone.a.pop();
    cone.b.pop();
    assert!(PolytopeGeometry::new(&cone).is_none());
    assert!(distance(&cone, &[0.0, 0.0, -1.0]).is_nan());
    assert_eq!(distance(&cone, &[1.0, 1.0, 1.0]), 0.0);
    // a half-space and a slab: no vertices
    let slab = Polytope {
        a: vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]],
        b: vec![1.0, 0.0],
    };
    assert!(PolytopeGeometry::new(&slab).is_none());
    // empty: x <= 0 and x >= 1 in a box
    let (mut empty, _) = cuboid([0.0; 3], [1.0; 3]);
    empty.a.push([1.0, 0.0, 0.0]);
    empty.b.push(-1.0);
    assert!(PolytopeGeometry::new(&empty).is_none());
    assert_eq!(penetration(&empty, &[0.5; 3]), 0.0);
    // a flat square in z = 0
    let (flat, _) = cuboid([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]);
    let g = PolytopeGeometry::new(&flat).expect("a flat polytope is fine");
    assert!((g.distance(&[0.5, 0.5, 2.0]) - 2.0).abs() < 1e-12);
    assert!((g.distance(&[3.0, 0.5, 0.0]) - 2.0).abs() < 1e-12);
    assert!((g.distance(&[2.0, 2.0, 1.0]) - 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(g.distance(&[0.5, 0.5, 0.0]), 0.0);
    assert_eq!(g.penetration(&[0.5, 0.5, 0.0]), 0.0);
    // zero rows: trivially true ones are ignored
    let mut z = t0();
    z.a.push([0.0; 3]);
    z.b.push(1.0);
    let gz = PolytopeGeometry::new(&z).unwrap();
    assert_eq!(gz.face_count(), 4);
    assert!((gz.distance(&[-1.0, -1.0, -1.0]) - 3f64.sqrt()).abs() < 1e-12);
}

#[test]
fn geometry_signed_distance() {
    let g = PolytopeGeometry::new(&cuboid([0.0; 3], [2.0; 3]).0).unwrap();
    assert!((g.signed_distance(&[1.0, 1.0, 1.0]) + 1.0).abs() < 1e-12);
    assert!((g.signed_distance(&[3.0, 1.0, 1.0]) - 1.0).abs() < 1e-12);
    assert_eq!(g.signed_distance(&[2.0, 1.0, 1.0]), 0.0);
}
