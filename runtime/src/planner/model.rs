//! The hybrid planners' models: `.hys` text compiled at run time with the scenario's numbers as
//! parameter values (the `--param` semantics of `hysc compile`), and the map from the compiled
//! MLD's variable names to the indices a planner writes.
//!
//! Nothing numeric about the models lives here: the abstraction, the obstacle shapes and
//! scales, the safety areas, the flight band and the between-samples switch are parameters of
//! the `.hys` files, and this module only computes their values from the scenario (the number
//! of obstacles and neighbours, the centroid of the reference shape, and the exact range of the
//! obstacle right-hand sides `C` over the mission area, which the big-M constants need).

use super::PlannerError;
use crate::scenario::{Scenario, Vec3};
use compiler::mld::Mld;
use compiler::params::ParamValue;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// The per-vehicle model shipped with hysc (models/uav_vehicle.hys), used when the scenario
/// names none.
pub const BUILTIN_VEHICLE_MODEL: &str = include_str!("../../../models/uav_vehicle.hys");
/// The centralized formation model shipped with hysc (models/uav_formation.hys).
pub const BUILTIN_FORMATION_MODEL: &str = include_str!("../../../models/uav_formation.hys");

/// A model's text and the name its diagnostics are reported under.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSource {
    /// File name for messages.
    pub file: String,
    /// The `.hys` text.
    pub text: String,
}

impl ModelSource {
    /// The model a scenario names (`hybrid.vehicle_model` or `hybrid.formation_model`), read
    /// relative to `base` (the scenario file's folder), or the built-in copy when it names none.
    pub fn resolve(
        named: Option<&str>,
        base: Option<&Path>,
        builtin_name: &str,
        builtin: &str,
    ) -> Result<ModelSource, PlannerError> {
        match named {
            None => Ok(ModelSource {
                file: format!("(built-in) models/{builtin_name}"),
                text: builtin.to_string(),
            }),
            Some(name) => {
                let path = match base {
                    Some(b) if Path::new(name).is_relative() => b.join(name),
                    _ => Path::new(name).to_path_buf(),
                };
                let text = std::fs::read_to_string(&path).map_err(|e| PlannerError::Read {
                    path: path.display().to_string(),
                    error: Arc::new(e),
                })?;
                Ok(ModelSource {
                    file: path.display().to_string(),
                    text,
                })
            }
        }
    }

    /// The scenario's vehicle model (`hybrid.vehicle_model`, or the built-in `uav_vehicle.hys`).
    pub fn vehicle(sc: &Scenario, base: Option<&Path>) -> Result<ModelSource, PlannerError> {
        let named = sc.hybrid.vehicle_model.as_deref();
        ModelSource::resolve(named, base, "uav_vehicle.hys", BUILTIN_VEHICLE_MODEL)
    }

    /// The scenario's formation model (`hybrid.formation_model`, or the built-in
    /// `uav_formation.hys`).
    pub fn formation(sc: &Scenario, base: Option<&Path>) -> Result<ModelSource, PlannerError> {
        let named = sc.hybrid.formation_model.as_deref();
        ModelSource::resolve(named, base, "uav_formation.hys", BUILTIN_FORMATION_MODEL)
    }
}

/// Compile a model with the given parameter values (the model's own values are overridden
/// quietly: the scenario supplies them on purpose). Errors carry every diagnostic.
pub fn compile_model(
    src: &ModelSource,
    params: BTreeMap<String, ParamValue>,
) -> Result<Mld, PlannerError> {
    let opts = compiler::Options {
        params,
        quiet_overrides: true,
        ..Default::default()
    };
    compiler::compile_source(&src.text, &src.file, &opts)
        .map(|c| c.mld)
        .map_err(|e| PlannerError::Model {
            file: src.file.clone(),
            source: src.text.clone(),
            diagnostics: e.diagnostics,
        })
}

/// The rectangular mission area `[lo, hi]` the models declare for positions.
pub fn mission_area(sc: &Scenario) -> (Vec3, Vec3) {
    (sc.mission.area_min, sc.mission.area_max)
}

/// Range of `a . q` over the box `lo <= q <= hi`.
fn row_range(a: &Vec3, lo: &Vec3, hi: &Vec3) -> (f64, f64) {
    let (mut mn, mut mx) = (0.0, 0.0);
    for c in 0..3 {
        let (u, v) = (a[c] * lo[c], a[c] * hi[c]);
        mn += u.min(v);
        mx += u.max(v);
    }
    (mn, mx)
}

/// The range `[Cmin, Cmax]` of every right-hand side `C_ij = b_j + k_i a_j q_i` for bodies
/// whose reference points `q_i` lie in their boxes: the real obstacles' reference points in the
/// mission area, a neighbour's `q = pos - g0 / kv` for a position in the mission area, with
/// the faces moved out by `hybrid.margin` (twice that for a neighbour, see
/// `Decentralized`). Widened by 1 % and 0.1 so that a body on
/// the area's edge is strictly inside.
fn c_range(sc: &Scenario, with_vehicles: bool) -> (f64, f64) {
    let (lo, hi) = mission_area(sc);
    let t = &sc.tetrahedron;
    let g0 = sc.reference_centroid();
    let margin = sc.hybrid.margin;
    let mut bodies: Vec<(f64, Vec3, Vec3, f64)> = sc
        .obstacles
        .iter()
        .map(|o| (o.scale, lo, hi, margin))
        .collect();
    if with_vehicles {
        let kv = sc.hybrid.vehicle_scale;
        let sh = |p: &Vec3| [0, 1, 2].map(|a| p[a] - g0[a] / kv);
        bodies.push((kv, sh(&lo), sh(&hi), 2.0 * margin));
    }
    let (mut cmin, mut cmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, blo, bhi, m) in &bodies {
        for (a, b) in t.a.iter().zip(&t.b) {
            let (mn, mx) = row_range(a, blo, bhi);
            cmin = cmin.min(b + k * mn);
            cmax = cmax.max(b + k * mx + margin_term(*m, *k, a));
        }
    }
    if !cmin.is_finite() {
        // no bodies at all: any range will do
        return (-1.0, 1.0);
    }
    let pad = 0.01 * (cmax - cmin) + 0.1;
    (cmin - pad, cmax + pad)
}

fn col(v: &[f64]) -> ParamValue {
    ParamValue::column(v.to_vec())
}

fn shape_params(sc: &Scenario, out: &mut BTreeMap<String, ParamValue>) -> Result<(), PlannerError> {
    let (alpha, beta) = sc.abstraction().map_err(PlannerError::Scenario)?;
    let h = &sc.hybrid;
    let t = &sc.tetrahedron;
    if t.a.len() != 4 {
        return Err(PlannerError::FaceCount(t.a.len()));
    }
    let (lo, hi) = mission_area(sc);
    let a_rows: Vec<Vec<f64>> = t.a.iter().map(|r| r.to_vec()).collect();
    out.insert("alpha".into(), col(&alpha));
    out.insert("beta".into(), col(&beta));
    out.insert("Thyb".into(), h.thyb.into());
    out.insert("Delta".into(), h.delta_max.into());
    out.insert(
        "A_obs".into(),
        ParamValue::matrix(a_rows).map_err(PlannerError::Param)?,
    );
    out.insert("B_obs".into(), col(&t.b));
    out.insert("NF".into(), (t.a.len() as f64).into());
    out.insert("sf".into(), h.safety_factor.into());
    out.insert("g0".into(), col(&sc.reference_centroid()));
    out.insert("pmin".into(), lo[0].min(lo[1]).into());
    out.insert("pmax".into(), hi[0].max(hi[1]).into());
    out.insert("zmin".into(), lo[2].into());
    out.insert("zmax".into(), hi[2].into());
    out.insert("zlow".into(), h.z_min.into());
    out.insert("zhigh".into(), h.z_max.into());
    out.insert(
        "between".into(),
        f64::from(u8::from(h.between_samples)).into(),
    );
    Ok(())
}

/// Parameter values of the per-vehicle model for a vehicle with `neighbours` other vehicles:
/// `M` obstacles (the real ones first, then one per neighbour), `S` safety areas (one per real
/// obstacle), scales `k`, and the rest of `shape_params`.
pub fn vehicle_params(
    sc: &Scenario,
    neighbours: usize,
) -> Result<BTreeMap<String, ParamValue>, PlannerError> {
    let mut out = BTreeMap::new();
    shape_params(sc, &mut out)?;
    let kv = sc.hybrid.vehicle_scale;
    let mut k: Vec<f64> = sc.obstacles.iter().map(|o| o.scale).collect();
    k.extend(std::iter::repeat_n(kv, neighbours));
    if k.is_empty() {
        return Err(PlannerError::NoObstacleOrNeighbour);
    }
    let kmax = k.iter().copied().fold(0.0, f64::max);
    let (cmin, cmax) = c_range(sc, neighbours > 0);
    out.insert("M".into(), (k.len() as f64).into());
    out.insert("S".into(), (sc.obstacles.len() as f64).into());
    out.insert("k".into(), col(&k));
    out.insert("kmax".into(), kmax.into());
    out.insert("Cmin".into(), cmin.into());
    out.insert("Cmax".into(), cmax.into());
    Ok(out)
}

/// Parameter values of the centralized model for `vehicles` vehicles and the real obstacles.
pub fn formation_params(
    sc: &Scenario,
    vehicles: usize,
) -> Result<BTreeMap<String, ParamValue>, PlannerError> {
    let mut out = BTreeMap::new();
    shape_params(sc, &mut out)?;
    if sc.obstacles.is_empty() {
        return Err(PlannerError::NoObstacle);
    }
    let k: Vec<f64> = sc.obstacles.iter().map(|o| o.scale).collect();
    let kv = sc.hybrid.vehicle_scale;
    let kmax = k.iter().copied().fold(kv, f64::max);
    let (cmin, cmax) = c_range(sc, false);
    out.insert("NV".into(), (vehicles as f64).into());
    out.insert("M".into(), (k.len() as f64).into());
    out.insert("k".into(), col(&k));
    out.insert("kv".into(), kv.into());
    out.insert("kmax".into(), kmax.into());
    out.insert("Cmin".into(), cmin.into());
    out.insert("Cmax".into(), cmax.into());
    Ok(out)
}

/// The part of a scenario that a compiled hybrid planner depends on: the scenario without the
/// places of its mission (starts, target, offsets, take-off delays, duration: the number of
/// vehicles stays), the obstacles' positions and velocities (their number, scales and radii
/// stay) and the tables no planner reads (`[faults]`, `[metrics]`, `[identify]`). Two
/// scenarios with equal keys fly with one compiled planner ([`super::Planner::reset`]).
pub fn model_key(sc: &Scenario) -> Scenario {
    let mut k = sc.clone();
    let m = &mut k.mission;
    m.leader_start = [0.0; 3];
    m.target = [0.0; 3];
    m.duration = 0.0;
    m.follower_starts.iter_mut().for_each(|p| *p = [0.0; 3]);
    m.follower_offsets.iter_mut().for_each(|p| *p = [0.0; 3]);
    m.takeoff_delays.iter_mut().for_each(|t| *t = 0.0);
    for o in &mut k.obstacles {
        o.position = [0.0; 3];
        o.velocity = [0.0; 3];
    }
    k.faults = Default::default();
    k.metrics = Default::default();
    k.identify = Default::default();
    k
}

/// `Ok` when `sc` flies with the planner compiled for `key` (see [`model_key`]).
pub(crate) fn check_key(key: &Scenario, sc: &Scenario) -> Result<(), PlannerError> {
    if *key == model_key(sc) {
        Ok(())
    } else {
        Err(PlannerError::ModelChanged)
    }
}

/// Index of a named entry in a list of names, or a mismatch error naming the model.
pub(crate) fn find(
    names: &[String],
    name: &str,
    kind: &'static str,
) -> Result<usize, PlannerError> {
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| PlannerError::Missing {
            kind,
            name: name.to_string(),
        })
}

/// `C_i = b + k a q + margin k |a|`: the right-hand sides of the body `q + T0 / k`, each face
/// moved out by `hybrid.margin`.
pub(crate) fn rhs(sc: &Scenario, k: f64, q: &Vec3) -> Vec<f64> {
    rhs_with_margin(sc, k, q, sc.hybrid.margin)
}

/// [`rhs`] with the faces moved out by `margin` (m) instead of `hybrid.margin`.
pub(crate) fn rhs_with_margin(sc: &Scenario, k: f64, q: &Vec3, margin: f64) -> Vec<f64> {
    let t = &sc.tetrahedron;
    t.a.iter()
        .zip(&t.b)
        .map(|(a, b)| b + k * (a[0] * q[0] + a[1] * q[1] + a[2] * q[2]) + margin_term(margin, k, a))
        .collect()
}

/// How far a margin (m) moves the face `k a p <= C` out, in units of `C`.
fn margin_term(margin: f64, k: f64, a: &Vec3) -> f64 {
    margin * k * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Face indicators `[k a_j p <= C_j]` of a position against one body's right-hand sides; all
/// zero when `p` is inside the body (the measured position cannot be changed, and the
/// between-samples rows must not make the step infeasible: only the next position is then
/// required outside).
pub(crate) fn faces_of(sc: &Scenario, k: f64, c: &[f64], p: &Vec3) -> Vec<f64> {
    let t = &sc.tetrahedron;
    let on: Vec<bool> =
        t.a.iter()
            .zip(c)
            .map(|(a, cj)| k * (a[0] * p[0] + a[1] * p[1] + a[2] * p[2]) <= *cj)
            .collect();
    if on.iter().all(|b| *b) {
        return vec![0.0; on.len()];
    }
    on.into_iter().map(|b| f64::from(u8::from(b))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_of_a_position_and_the_inside_reset() {
        let sc = Scenario::default();
        let (k, q) = (sc.obstacles[0].scale, sc.obstacles[0].position);
        let c = rhs(&sc, k, &q);
        // C_i = B + k A p_i: zero on the first three faces for p_i at the origin's image
        let inside = sc
            .obstacle_polytope(0, &q)
            .unwrap()
            .vertex_centroid()
            .unwrap();
        assert_eq!(
            faces_of(&sc, k, &c, &inside),
            vec![0.0; 4],
            "inside: all reset to 0"
        );
        // below the obstacle: only the floor face (z >= q_z) is violated
        let below = [inside[0], inside[1], q[2] - 1.0];
        assert_eq!(faces_of(&sc, k, &c, &below), vec![0.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn the_margin_moves_every_face_out_by_its_distance() {
        let mut sc = Scenario::default();
        let (k, q) = (sc.obstacles[1].scale, sc.obstacles[1].position);
        let plain = rhs(&sc, k, &q);
        sc.hybrid.margin = 0.4;
        let wide = rhs(&sc, k, &q);
        for (j, a) in sc.tetrahedron.a.iter().enumerate() {
            // a point on face j, moved out along the face's unit normal by the margin, is on
            // the enlarged face
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let on = [0, 1, 2].map(|c| a[c] * plain[j] / (k * n * n));
            let out = [0, 1, 2].map(|c| on[c] + 0.4 * a[c] / n);
            let f = |p: &Vec3| k * (a[0] * p[0] + a[1] * p[1] + a[2] * p[2]);
            assert!((f(&on) - plain[j]).abs() < 1e-9);
            assert!((f(&out) - wide[j]).abs() < 1e-9, "face {j}");
        }
        // still inside the range the big-M constants assume
        let (cmin, cmax) = c_range(&sc, true);
        assert!(wide.iter().all(|c| (cmin..=cmax).contains(c)));
        // a position 0.3 m below the floor face is outside the body, inside the enlarged one
        let below = [q[0] + 1.0, q[1] + 1.0, q[2] - 0.3];
        assert_eq!(faces_of(&sc, k, &plain, &below), vec![0.0, 1.0, 1.0, 1.0]);
        assert_eq!(faces_of(&sc, k, &wide, &below), vec![0.0; 4]);
    }

    #[test]
    fn c_range_covers_every_body_in_the_area() {
        let mut sc = Scenario::default();
        sc.hybrid.margin = 1.0;
        let (cmin, cmax) = c_range(&sc, true);
        let (lo, hi) = mission_area(&sc);
        let g0 = sc.reference_centroid();
        let kv = sc.hybrid.vehicle_scale;
        for corner in 0..8 {
            let p = [0, 1, 2].map(|a| if corner >> a & 1 == 1 { hi[a] } else { lo[a] });
            for o in &sc.obstacles {
                assert!(rhs(&sc, o.scale, &p)
                    .iter()
                    .all(|c| (cmin..=cmax).contains(c)));
            }
            let q = [0, 1, 2].map(|a| p[a] - g0[a] / kv);
            assert!(rhs(&sc, kv, &q).iter().all(|c| (cmin..=cmax).contains(c)));
        }
    }
}
