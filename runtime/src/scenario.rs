//! The scenario file (TOML): vehicle, lower layer, hybrid layer, obstacles, mission, potential
//! fields, figures of merit, identification. Every table and field is optional; a missing one takes
//! the value of `../shared/spec/scenario.md` (the reference mission), so an empty file is the
//! reference mission. Unknown fields are errors (a typo must not silently fall back to a default).

use crate::mpc::hybrid::Formulation;
use crate::mpc::linear::LmpcSettings;
use crate::plant::QuadParams;
use faults::Faults;
use serde::{Deserialize, Serialize};

mod error;
pub mod faults;
mod validate;

pub use error::ScenarioError;
use validate::check_array_lengths;
pub use validate::key_path_at;

/// A position or vector `(x, y, z)`.
pub type Vec3 = [f64; 3];

/// The whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Physical parameters of every vehicle.
    pub vehicle: QuadParams,
    /// The linear MPC of every vehicle.
    pub lower: LmpcSettings,
    /// The hybrid MPC layer.
    pub hybrid: HybridSettings,
    /// The obstacle shape shared by all obstacles and vehicles.
    pub tetrahedron: Tetrahedron,
    /// The real obstacles (`[[obstacles]]`); an empty array means none.
    pub obstacles: Vec<Obstacle>,
    /// Vehicles, starts, target, formation.
    pub mission: Mission,
    /// The potential-field comparison planner.
    pub potential: PotentialSettings,
    /// Figures of merit.
    pub metrics: MetricsSettings,
    /// Identification runs of the hybrid abstraction (`hysc identify`).
    pub identify: IdentifySettings,
    /// Values fitted by `hysc identify --write`, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub identified: Option<Identified>,
    /// Faults injected into the closed loop (`[faults]`; none by default).
    #[serde(skip_serializing_if = "Faults::is_empty")]
    pub faults: Faults,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            vehicle: QuadParams::default(),
            lower: LmpcSettings::default(),
            hybrid: HybridSettings::default(),
            tetrahedron: Tetrahedron::default(),
            obstacles: default_obstacles(),
            mission: Mission::default(),
            potential: PotentialSettings::default(),
            metrics: MetricsSettings::default(),
            identify: IdentifySettings::default(),
            identified: None,
            faults: Faults::default(),
        }
    }
}

/// Which alpha/beta the hybrid layer's abstraction uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AbstractionSource {
    /// `hybrid.alpha` and `hybrid.beta` (the paper's 0.6 / 0.4 by default).
    #[default]
    Settings,
    /// The `[identified]` table (written by `hysc identify --write`); an error when absent.
    Identified,
}

/// The hybrid MPC layer (paper 2.3-2.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HybridSettings {
    /// Sample time Thyb (s); a whole multiple of `lower.ts`.
    pub thyb: f64,
    /// Prediction horizon NH.
    pub horizon: usize,
    /// Abstraction `a(k+1) = alpha a(k) + beta a_d(k)`: alpha per axis (x, y, z).
    pub alpha: Vec3,
    /// Abstraction beta per axis (x, y, z).
    pub beta: Vec3,
    /// Where the abstraction's alpha/beta come from.
    pub abstraction: AbstractionSource,
    /// Bound Delta on each setpoint increment (m per hybrid step).
    pub delta_max: f64,
    /// Weight Qy on the tracking error (times the identity).
    pub q_y: f64,
    /// Weight R on the setpoint increments (times the identity).
    pub r: f64,
    /// Weight Qg on the safety-area indicators gamma (times the identity).
    pub q_gamma: f64,
    /// Flight band: lowest predicted altitude (m).
    pub z_min: f64,
    /// Flight band: highest predicted altitude (m).
    pub z_max: f64,
    /// Keep the previous step's binaries and require one common separating face (segments
    /// between samples are then outside the obstacles). Off reproduces the paper.
    pub between_samples: bool,
    /// Scale k_v of the tetrahedron around each neighbouring vehicle.
    pub vehicle_scale: f64,
    /// Safety areas: `ks = k / (1 + safety_factor k)`.
    pub safety_factor: f64,
    /// Margin (m, 0 or more) by which the hybrid models enlarge the bodies they avoid: each
    /// face of a real obstacle moves out by this distance, `k a_j p <= C_j + margin k |a_j|`,
    /// and each face of a neighbour in the per-vehicle model by twice it (both vehicles' paths
    /// stray). It covers the distance between the path a vehicle flies and the abstraction's
    /// predicted segment, which `hysc identify` measures. The centralized model's vehicle
    /// pairs get none (their rows are in the model). 0 (the default) reproduces the paper.
    pub margin: f64,
    /// The per-vehicle hybrid model (`.hys`), a path relative to the scenario file's folder;
    /// `None`: the built-in copy of `models/uav_vehicle.hys`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicle_model: Option<String>,
    /// The centralized hybrid model of the whole formation (`.hys`), relative to the scenario
    /// file's folder; `None`: the built-in copy of `models/uav_formation.hys`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub formation_model: Option<String>,
    /// Time limit of one hybrid solve (s, positive); `None`: `thyb` (a real-time step).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<f64>,
    /// How each hybrid MIQP is posed: `"condensed"` (default) or `"sparse"` (states as
    /// variables with equality rows, as a YALMIP or CPLEX-API user writes it; for comparison
    /// and benchmarks, e.g. with `--dump-miqp`).
    pub formulation: Formulation,
}

impl Default for HybridSettings {
    fn default() -> Self {
        HybridSettings {
            thyb: 1.5,
            horizon: 10,
            alpha: [0.6; 3],
            beta: [0.4; 3],
            abstraction: AbstractionSource::Settings,
            delta_max: 2.25,
            q_y: 0.01,
            r: 0.1,
            q_gamma: 10.0,
            z_min: 0.0,
            z_max: 7.0,
            between_samples: true,
            vehicle_scale: 0.5,
            safety_factor: 15.0 / 20.0,
            margin: 0.0,
            vehicle_model: None,
            formation_model: None,
            time_limit: None,
            formulation: Formulation::Condensed,
        }
    }
}

/// The reference tetrahedron `T0 = { p : A p <= b }`; obstacle i is `p_i + T0 / k_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tetrahedron {
    /// Face normals, one row per face.
    pub a: Vec<Vec3>,
    /// Right-hand sides, one per face.
    pub b: Vec<f64>,
}

impl Default for Tetrahedron {
    fn default() -> Self {
        Tetrahedron {
            a: vec![
                [0.0, 0.0, -1.0],
                [0.0, -3.0, 1.0],
                [-3.0, 0.0, 1.0],
                [1.0, 1.0, 1.0 / 3.0],
            ],
            b: vec![0.0, 0.0, 0.0, 2.5],
        }
    }
}

/// A polytope `{ p : a p <= b }` in 3-D (an obstacle, a safety area, a neighbour's shape).
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    /// Face normals, one row per face.
    pub a: Vec<Vec3>,
    /// Right-hand sides, one per face.
    pub b: Vec<f64>,
}

fn dot3(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Polytope {
    /// True when `p` satisfies every face within `tol`.
    pub fn contains(&self, p: &Vec3, tol: f64) -> bool {
        self.a
            .iter()
            .zip(&self.b)
            .all(|(r, b)| dot3(r, p) <= b + tol)
    }

    /// Largest face violation `max_j (a_j p - b_j)`: negative inside, positive outside.
    pub fn max_face_value(&self, p: &Vec3) -> f64 {
        self.a
            .iter()
            .zip(&self.b)
            .map(|(r, b)| dot3(r, p) - b)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The set `q + T / k` for this polytope `T`: `{ p : k a (p - q) <= b }`, written as rows
    /// `(k a) p <= b + (k a) q`.
    pub fn scaled_translated(&self, k: f64, q: &Vec3) -> Polytope {
        let a: Vec<Vec3> = self
            .a
            .iter()
            .map(|r| [k * r[0], k * r[1], k * r[2]])
            .collect();
        let b = a.iter().zip(&self.b).map(|(r, b)| b + dot3(r, q)).collect();
        Polytope { a, b }
    }

    /// The vertices: every feasible intersection of three faces (duplicates merged).
    pub fn vertices(&self) -> Vec<Vec3> {
        let m = self.a.len();
        let mut out: Vec<Vec3> = Vec::new();
        for i in 0..m {
            for j in i + 1..m {
                for l in j + 1..m {
                    let mat = nalgebra::Matrix3::from_rows(&[
                        nalgebra::RowVector3::from(self.a[i]),
                        nalgebra::RowVector3::from(self.a[j]),
                        nalgebra::RowVector3::from(self.a[l]),
                    ]);
                    let rhs = nalgebra::Vector3::new(self.b[i], self.b[j], self.b[l]);
                    if let Some(v) = mat.lu().solve(&rhs) {
                        let v = [v[0], v[1], v[2]];
                        let scale = 1.0 + v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                        if v.iter().all(|x| x.is_finite())
                            && self.contains(&v, 1e-9 * scale)
                            && !out
                                .iter()
                                .any(|w| (0..3).all(|c| (w[c] - v[c]).abs() <= 1e-9 * scale))
                        {
                            out.push(v);
                        }
                    }
                }
            }
        }
        out
    }

    /// The mean of the vertices (the centroid for a simplex such as a tetrahedron).
    pub fn vertex_centroid(&self) -> Option<Vec3> {
        let v = self.vertices();
        if v.is_empty() {
            return None;
        }
        let n = v.len() as f64;
        let mut c = [0.0; 3];
        for p in &v {
            for k in 0..3 {
                c[k] += p[k] / n;
            }
        }
        Some(c)
    }
}

impl Tetrahedron {
    /// The reference shape as a polytope.
    pub fn polytope(&self) -> Polytope {
        Polytope {
            a: self.a.clone(),
            b: self.b.clone(),
        }
    }
}

impl Scenario {
    /// The centroid of the reference tetrahedron T0.
    pub fn reference_centroid(&self) -> Vec3 {
        self.tetrahedron
            .polytope()
            .vertex_centroid()
            .unwrap_or([0.0; 3])
    }

    /// Obstacle `i` at its reference point `p`: `p + T0 / k_i`.
    pub fn obstacle_polytope(&self, i: usize, p: &Vec3) -> Option<Polytope> {
        let o = self.obstacles.get(i)?;
        Some(self.tetrahedron.polytope().scaled_translated(o.scale, p))
    }

    /// The safety area of obstacle `i` at reference point `p`: the tetrahedron of scale
    /// `ks = k / (1 + safety_factor k)` with the obstacle's centroid.
    pub fn safety_polytope(&self, i: usize, p: &Vec3) -> Option<Polytope> {
        let o = self.obstacles.get(i)?;
        let k = o.scale;
        let ks = k / (1.0 + self.hybrid.safety_factor * k);
        let c0 = self.reference_centroid();
        let q = [0, 1, 2].map(|a| p[a] + c0[a] * (1.0 / k - 1.0 / ks));
        Some(self.tetrahedron.polytope().scaled_translated(ks, &q))
    }

    /// A neighbouring vehicle at `pos` seen as an obstacle: `T0 / k_v` with its centroid at `pos`.
    pub fn vehicle_polytope(&self, pos: &Vec3) -> Polytope {
        let kv = self.hybrid.vehicle_scale;
        let c0 = self.reference_centroid();
        let q = [0, 1, 2].map(|a| pos[a] - c0[a] / kv);
        self.tetrahedron.polytope().scaled_translated(kv, &q)
    }
}

/// One real obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Reference point p_i (m).
    pub position: Vec3,
    /// Scale factor k_i (the obstacle is `p_i + T0 / k_i`).
    pub scale: f64,
    /// Radius of its sphere for the potential-field planner (m).
    pub radius: f64,
    /// Constant velocity (m/s); zero for a fixed obstacle.
    #[serde(default)]
    pub velocity: Vec3,
}

fn default_obstacles() -> Vec<Obstacle> {
    let p = [
        [6.0, 4.6, 0.0],
        [11.5, 12.9, 1.0],
        [19.0, 17.6, 1.6],
        [25.2, 26.7, 3.3],
    ];
    let k = [5.0 / 10.0, 5.0 / 11.0, 5.0 / 16.0, 11.0 / 27.0];
    let r = [2.5, 3.0, 3.5, 2.5];
    (0..4)
        .map(|i| Obstacle {
            position: p[i],
            scale: k[i],
            radius: r[i],
            velocity: [0.0; 3],
        })
        .collect()
}

/// Vehicles, starts, target, formation, duration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Mission {
    /// Leader start (m).
    pub leader_start: Vec3,
    /// Follower starts (m), one per follower.
    pub follower_starts: Vec<Vec3>,
    /// Leader target (m).
    pub target: Vec3,
    /// Formation offsets `p_d`: follower j keeps `p_L - p_d[j]`.
    pub follower_offsets: Vec<Vec3>,
    /// Take-off delay of each follower after the leader (s).
    pub takeoff_delays: Vec<f64>,
    /// Simulated time (s).
    pub duration: f64,
    /// Lower corner of the mission area (m): the bounds the hybrid models declare for positions
    /// (`uav_vehicle.hys`: `pmin`, `pmin`, `zmin`; the obstacles' right-hand-side bounds are
    /// derived for reference points in the same box). Starts, target and obstacles must lie in it.
    pub area_min: Vec3,
    /// Upper corner of the mission area (m; `pmax`, `pmax`, `zmax` of the models).
    pub area_max: Vec3,
}

impl Default for Mission {
    fn default() -> Self {
        Mission {
            leader_start: [0.0, 0.0, 0.0],
            follower_starts: vec![[-2.0, -2.0, 0.0], [-4.0, -4.0, 0.0]],
            target: [35.0, 35.0, 6.0],
            follower_offsets: vec![[6.0, 1.0, 0.0], [1.0, 6.0, 0.0]],
            takeoff_delays: vec![2.5, 5.0],
            duration: 300.0,
            area_min: [-10.0, -10.0, -1.0],
            area_max: [45.0, 45.0, 10.0],
        }
    }
}

/// The potential-field planner (paper 3, Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PotentialSettings {
    /// Attraction gain K_t.
    pub k_t: f64,
    /// Vehicle radius r_q (m).
    pub r_q: f64,
    /// Vehicle-vehicle repulsion gain K_ca.
    pub k_ca: f64,
    /// Obstacle repulsion gain K_oa.
    pub k_oa: f64,
    /// Speed gain of the safety radius K_sav (s).
    pub k_sav: f64,
    /// Altitude limit of the lower layer with this planner (m, paper 4.3).
    pub z_max: f64,
}

impl Default for PotentialSettings {
    fn default() -> Self {
        PotentialSettings {
            k_t: 0.15,
            r_q: 1.3,
            k_ca: 10.0,
            k_oa: 40.0,
            k_sav: 2.0,
            z_max: 22.4,
        }
    }
}

/// Figures of merit (paper Table 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSettings {
    /// First sample of the sums (inclusive).
    pub first_sample: usize,
    /// Last sample of the sums (inclusive).
    pub last_sample: usize,
    /// Distance to the target that counts as reached (m).
    pub target_tolerance: f64,
    /// Two vehicles whose centres are closer than this collide (m; our choice: two rotor spans,
    /// 0.5 m). Starts closer than this are rejected by the validation.
    pub vehicle_collision_distance: f64,
}

impl Default for MetricsSettings {
    fn default() -> Self {
        MetricsSettings {
            first_sample: 350,
            last_sample: 4200,
            target_tolerance: 0.5,
            vehicle_collision_distance: 0.5,
        }
    }
}

/// The identification experiment of `hysc identify`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifySettings {
    /// Number of setpoint steps, each held for Thyb.
    pub steps: usize,
    /// Each step moves each setpoint coordinate by a uniform amount in `[-amplitude, amplitude]`
    /// (m); the altitude setpoint is reflected at zero.
    pub amplitude: f64,
    /// Seed of the step sequence.
    pub seed: u64,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        IdentifySettings {
            steps: 100,
            amplitude: 3.0,
            seed: 0,
        }
    }
}

/// The fit of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisFit {
    /// alpha of `a(k+1) = alpha a(k) + beta a_d(k)`.
    pub alpha: f64,
    /// beta.
    pub beta: f64,
    /// Root-mean-square one-step residual (m).
    pub rmse: f64,
}

/// Fitted abstraction per axis (the `[identified]` table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identified {
    /// x axis.
    pub x: AxisFit,
    /// y axis.
    pub y: AxisFit,
    /// z axis.
    pub z: AxisFit,
}

impl Scenario {
    /// Parse and validate a scenario from TOML text.
    ///
    /// A parse error's message starts with the dotted key path of the offending key or value
    /// (`mission.target: invalid length 0, expected an array of length 3`,
    /// `obstacles[2].position: ...`, `vehicle.mas: unknown field ...`); arrays longer than the
    /// field's fixed length (`target = [1, 2, 3, 4]`) are errors too.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let sc: Scenario = toml::from_str(text).map_err(|e| {
            let span = e.span();
            let message = e.message().trim_end();
            let message = match span.as_ref().and_then(|sp| key_path_at(text, sp)) {
                Some(path) => format!("{path}: {message}"),
                None => message.to_string(),
            };
            ScenarioError::Parse { message, span }
        })?;
        check_array_lengths(text, &sc)?;
        sc.validate()?;
        Ok(sc)
    }

    /// The scenario as TOML text (every field, defaults included).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// The starts of all vehicles: the leader's, then the followers' in order.
    pub fn starts(&self) -> Vec<Vec3> {
        std::iter::once(self.mission.leader_start)
            .chain(self.mission.follower_starts.iter().copied())
            .collect()
    }

    /// The key of vehicle `v`'s start (`mission.leader_start` for 0,
    /// `mission.follower_starts[v - 1]` for the others), for messages.
    pub fn start_key(v: usize) -> String {
        if v == 0 {
            "mission.leader_start".into()
        } else {
            format!("mission.follower_starts[{}]", v - 1)
        }
    }

    /// Samples of the lower layer per hybrid step (`thyb / ts`, validated to be whole).
    pub fn samples_per_hybrid_step(&self) -> usize {
        (self.hybrid.thyb / self.lower.ts).round() as usize
    }

    /// Lower-layer samples of the whole mission.
    pub fn mission_samples(&self) -> usize {
        (self.mission.duration / self.lower.ts).round() as usize
    }

    /// The alpha, beta per axis the hybrid layer uses (per `hybrid.abstraction`).
    pub fn abstraction(&self) -> Result<(Vec3, Vec3), ScenarioError> {
        match self.hybrid.abstraction {
            AbstractionSource::Settings => Ok((self.hybrid.alpha, self.hybrid.beta)),
            AbstractionSource::Identified => match &self.identified {
                Some(id) => Ok((
                    [id.x.alpha, id.y.alpha, id.z.alpha],
                    [id.x.beta, id.y.beta, id.z.beta],
                )),
                None => Err(ScenarioError::NoIdentified),
            },
        }
    }
}

/// Replace (or append) the `[identified]` table of a scenario's TOML text, keeping every other
/// line as it was. The result is checked to parse back to the same scenario with `fit` added.
pub fn write_identified(text: &str, fit: &Identified) -> Result<String, ScenarioError> {
    let before = Scenario::from_toml(text)?;
    let mut out = String::with_capacity(text.len() + 256);
    let mut skipping = false;
    let mut replaced = false;
    let block =
        format!(
        "[identified]\n# fitted by `hysc identify --write`: a(k+1) = alpha a(k) + beta a_d(k)\n\
         x = {{ alpha = {}, beta = {}, rmse = {} }}\n\
         y = {{ alpha = {}, beta = {}, rmse = {} }}\n\
         z = {{ alpha = {}, beta = {}, rmse = {} }}\n",
        fit.x.alpha, fit.x.beta, fit.x.rmse, fit.y.alpha, fit.y.beta, fit.y.rmse, fit.z.alpha,
        fit.z.beta, fit.z.rmse
    );
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        let header = t.starts_with('[');
        if header {
            let name = t
                .trim_start_matches('[')
                .split([']', '#'])
                .next()
                .unwrap_or("")
                .trim();
            let is_ident =
                !t.starts_with("[[") && (name == "identified" || name.starts_with("identified."));
            if is_ident {
                if !replaced {
                    out.push_str(&block);
                    replaced = true;
                }
                skipping = true;
                continue;
            }
            skipping = false;
        }
        if !skipping {
            out.push_str(line);
        }
    }
    if !replaced {
        if !out.is_empty() && !out.ends_with('\n') {
            out.push('\n');
        }
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&block);
    }
    let after = Scenario::from_toml(&out)?;
    let mut expect = before;
    expect.identified = Some(*fit);
    if after != expect {
        return Err(ScenarioError::IdentifiedRewrite);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_reference_mission() {
        let s = Scenario::from_toml("").unwrap();
        assert_eq!(s, Scenario::default());
        assert_eq!(s.samples_per_hybrid_step(), 21);
        assert_eq!(s.mission_samples(), 4200);
        assert_eq!(s.obstacles.len(), 4);
        assert!((s.vehicle.hover_voltage() - 4.96444).abs() < 1e-5);
    }

    #[test]
    fn round_trip_through_toml() {
        let s = Scenario::default();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn reference_shapes_match_the_spec() {
        let sc = Scenario::default();
        let mut v = sc.tetrahedron.polytope().vertices();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut want = vec![
            [0.0, 0.0, 0.0],
            [2.5, 0.0, 0.0],
            [0.0, 2.5, 0.0],
            [5.0 / 6.0, 5.0 / 6.0, 2.5],
        ];
        want.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(v.len(), 4);
        for (a, b) in v.iter().zip(&want) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-12, "{v:?}");
            }
        }
        let c0 = sc.reference_centroid();
        assert!((c0[0] - (2.5 + 5.0 / 6.0) / 4.0).abs() < 1e-12);
        assert!((c0[2] - 2.5 / 4.0).abs() < 1e-12);
        for i in 0..4 {
            let p = sc.obstacles[i].position;
            let k = sc.obstacles[i].scale;
            let ob = sc.obstacle_polytope(i, &p).unwrap();
            // p_i + T0 / k_i: its vertices are p_i + v / k_i
            assert!(ob.contains(&p, 1e-12));
            let c = ob.vertex_centroid().unwrap();
            for a in 0..3 {
                assert!((c[a] - (p[a] + c0[a] / k)).abs() < 1e-9);
            }
            // the safety area is larger, has the same centroid, and contains the obstacle
            let sa = sc.safety_polytope(i, &p).unwrap();
            let cs = sa.vertex_centroid().unwrap();
            for a in 0..3 {
                assert!((cs[a] - c[a]).abs() < 1e-9);
            }
            for vtx in ob.vertices() {
                assert!(sa.contains(&vtx, 1e-9));
                assert!(sa.max_face_value(&vtx) < -1e-3, "strictly inside");
            }
        }
        let nb = sc.vehicle_polytope(&[1.0, 2.0, 3.0]);
        let c = nb.vertex_centroid().unwrap();
        assert!((c[0] - 1.0).abs() < 1e-12 && (c[1] - 2.0).abs() < 1e-12);
        assert!(nb.contains(&[1.0, 2.0, 3.0], 0.0));
        assert!(!nb.contains(&[1.0, 2.0, 10.0], 0.0));
    }

    fn fit(a: f64) -> Identified {
        let f = AxisFit {
            alpha: a,
            beta: 1.0 - a,
            rmse: 0.01,
        };
        Identified { x: f, y: f, z: f }
    }

    #[test]
    fn write_identified_keeps_the_rest_and_replaces_an_old_block() {
        let text = "# my mission\n[vehicle]\nmass = 0.5 # heavier\n\n[identified]\nx = { alpha = \
                    0.1, beta = 0.9, rmse = 0.0 }\ny = { alpha = 0.1, beta = 0.9, rmse = 0.0 \
                    }\nz = { alpha = 0.1, beta = 0.9, rmse = 0.0 }\n\n[mission]\nduration = 10.0\n";
        let out = write_identified(text, &fit(0.4)).unwrap();
        assert!(out.starts_with("# my mission\n[vehicle]\nmass = 0.5 # heavier\n"));
        assert!(out.contains("[mission]\nduration = 10.0\n"));
        let s = Scenario::from_toml(&out).unwrap();
        assert_eq!(s.identified, Some(fit(0.4)));
        assert_eq!(s.vehicle.mass, 0.5);
        assert_eq!(s.mission.duration, 10.0);
        assert_eq!(out.matches("[identified]").count(), 1);
        // appended when absent
        let out2 = write_identified("[mission]\nduration = 10.0", &fit(0.3)).unwrap();
        assert!(out2.starts_with("[mission]\nduration = 10.0\n\n[identified]"));
        // and idempotent
        let out3 = write_identified(&out2, &fit(0.3)).unwrap();
        assert_eq!(out2, out3);
    }
}
