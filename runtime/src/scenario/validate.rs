//! The validation of a scenario (ranges, consistency, placement) and the dotted TOML key paths
//! that locate a parse error (`obstacles[2].position`, `mission.follower_starts[1]`).

use super::{Scenario, ScenarioError, Vec3};
use std::ops::Range;

/// Tolerance of "inside an obstacle / a vehicle's shape" in the validation: a point on the
/// boundary counts as inside (the runtime's face binaries `a p <= C` all hold there).
const INSIDE_TOL: f64 = 1e-9;

fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        format!("{k:?}")
    }
}

fn join_key(prefix: &str, k: &str) -> String {
    if prefix.is_empty() {
        toml_key(k)
    } else {
        format!("{prefix}.{}", toml_key(k))
    }
}

/// The dotted key path (array elements as `[i]`, e.g. `obstacles[2].position` or
/// `mission.follower_starts[1]`) of the smallest key or value of the TOML `text` whose byte span
/// holds `span`; for a span inside no key or value, the key on the span's line under the last
/// table header before it. `None` when nothing matches (an empty document, say).
pub fn key_path_at(text: &str, span: &Range<usize>) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    // (span length, depth, path) of the best candidate
    type Best = Option<(usize, usize, String)>;
    fn consider(
        best: &mut Best,
        node: Range<usize>,
        target: &Range<usize>,
        path: &str,
        depth: usize,
    ) {
        if node.start <= target.start && target.end <= node.end && !path.is_empty() {
            let len = node.end - node.start;
            let better = match best {
                None => true,
                Some((l, d, _)) => len < *l || (len == *l && depth > *d),
            };
            if better {
                *best = Some((len, depth, path.to_string()));
            }
        }
    }
    fn walk(v: &DeValue<'_>, path: &str, depth: usize, target: &Range<usize>, best: &mut Best) {
        match v {
            DeValue::Table(t) => {
                for (k, val) in t.iter() {
                    let p = join_key(path, k.get_ref());
                    consider(best, k.span(), target, &p, depth + 1);
                    consider(best, val.span(), target, &p, depth + 1);
                    walk(val.get_ref(), &p, depth + 1, target, best);
                }
            }
            DeValue::Array(a) => {
                for (i, val) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    consider(best, val.span(), target, &p, depth + 1);
                    walk(val.get_ref(), &p, depth + 1, target, best);
                }
            }
            _ => {}
        }
    }
    let (root, _errors) = DeTable::parse_recoverable(text);
    let mut best: Best = None;
    walk(&DeValue::Table(root.into_inner()), "", 0, span, &mut best);
    best.map(|b| b.2)
        .or_else(|| key_path_by_lines(text, span.start))
}

/// The fallback of [`key_path_at`]: the last table header before byte `at` (`[a.b]`, or
/// `[[a]]` with its index) and the key of `at`'s line, if it has one.
fn key_path_by_lines(text: &str, at: usize) -> Option<String> {
    let mut header = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let end = offset + line.len();
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("[[") {
            let name = rest.split("]]").next().unwrap_or("").trim().to_string();
            let n = counts.entry(name.clone()).or_insert(0);
            header = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(rest) = t.strip_prefix('[') {
            header = rest.split(']').next().unwrap_or("").trim().to_string();
        }
        if at < end || end == text.len() {
            let key = if t.starts_with('[') {
                None
            } else {
                t.split_once('=')
                    .map(|(k, _)| k.trim())
                    .filter(|k| !k.is_empty() && !k.starts_with('#'))
            };
            return match key {
                Some(k) if header.is_empty() => Some(k.to_string()),
                Some(k) => Some(format!("{header}.{k}")),
                None if header.is_empty() => None,
                None => Some(header),
            };
        }
        offset = end;
    }
    None
}

/// Arrays of the source longer than the field they fill (serde fills a fixed-size array such
/// as a position from the first elements and ignores the rest): compare the length of every
/// array of `text` with the same value of the parsed scenario written back.
pub(super) fn check_array_lengths(text: &str, sc: &Scenario) -> Result<(), ScenarioError> {
    use toml::de::{DeTable, DeValue};
    fn walk(
        src: &DeValue<'_>,
        span: Range<usize>,
        ser: &toml::Value,
        path: &str,
    ) -> Result<(), ScenarioError> {
        match (src, ser) {
            (DeValue::Array(a), toml::Value::Array(b)) => {
                if a.len() != b.len() {
                    return Err(ScenarioError::Parse {
                        message: format!(
                            "{path}: invalid length {}, expected an array of length {}",
                            a.len(),
                            b.len()
                        ),
                        span: Some(span),
                    });
                }
                for (i, (x, y)) in a.iter().zip(b).enumerate() {
                    walk(x.get_ref(), x.span(), y, &format!("{path}[{i}]"))?;
                }
            }
            (DeValue::Table(t), toml::Value::Table(u)) => {
                for (k, v) in t.iter() {
                    if let Some(w) = u.get(k.get_ref().as_ref()) {
                        walk(v.get_ref(), v.span(), w, &join_key(path, k.get_ref()))?;
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }
    let (Ok(src), Ok(ser)) = (DeTable::parse(text), toml::Value::try_from(sc)) else {
        return Ok(());
    };
    let span = src.span();
    walk(&DeValue::Table(src.into_inner()), span, &ser, "")
}

/// `name` must be finite on every axis.
fn fin3(name: &str, v: &Vec3) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ScenarioError::NotFinite {
            field: name.to_string(),
        })
    }
}

/// `name` must be finite and positive.
fn pos(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::NotPositive {
            field: name.to_string(),
            value: v,
        })
    }
}

/// `name` must be finite and not negative.
fn nonneg(name: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::Negative {
            field: name.to_string(),
            value: v,
        })
    }
}

impl Scenario {
    /// Check ranges and consistency; the message names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.vehicle.validate()?;
        self.lower.validate(&self.vehicle)?;
        self.validate_hybrid()?;
        self.validate_shapes()?;
        self.validate_mission()?;
        self.validate_settings()?;
        self.abstraction()?;
        self.validate_placement()?;
        self.validate_faults()
    }

    /// The `[hybrid]` table.
    fn validate_hybrid(&self) -> Result<(), ScenarioError> {
        let h = &self.hybrid;
        pos("hybrid.thyb", h.thyb)?;
        let ratio = h.thyb / self.lower.ts;
        if ratio.round() < 1.0 || (ratio - ratio.round()).abs() > 1e-6 {
            return Err(ScenarioError::ThybMultiple {
                thyb: h.thyb,
                ts: self.lower.ts,
            });
        }
        if h.horizon == 0 || h.horizon > 200 {
            return Err(ScenarioError::Horizon(h.horizon));
        }
        fin3("hybrid.alpha", &h.alpha)?;
        fin3("hybrid.beta", &h.beta)?;
        pos("hybrid.delta_max", h.delta_max)?;
        nonneg("hybrid.q_y", h.q_y)?;
        pos("hybrid.r", h.r)?;
        nonneg("hybrid.q_gamma", h.q_gamma)?;
        if !(h.z_min.is_finite() && h.z_max.is_finite() && h.z_min < h.z_max) {
            return Err(ScenarioError::AltitudeRange);
        }
        pos("hybrid.vehicle_scale", h.vehicle_scale)?;
        nonneg("hybrid.safety_factor", h.safety_factor)?;
        nonneg("hybrid.margin", h.margin)?;
        if let Some(t) = h.time_limit {
            pos("hybrid.time_limit", t)?;
        }
        for (name, path) in [
            ("hybrid.vehicle_model", &h.vehicle_model),
            ("hybrid.formation_model", &h.formation_model),
        ] {
            if path.as_deref().is_some_and(|p| p.trim().is_empty()) {
                return Err(ScenarioError::EmptyModelPath(name));
            }
        }
        Ok(())
    }

    /// The reference tetrahedron and the obstacles.
    fn validate_shapes(&self) -> Result<(), ScenarioError> {
        let t = &self.tetrahedron;
        if t.a.len() != t.b.len() || t.a.is_empty() {
            return Err(ScenarioError::TetrahedronShape {
                rows: t.a.len(),
                entries: t.b.len(),
            });
        }
        for (i, row) in t.a.iter().enumerate() {
            fin3(&format!("tetrahedron.a[{i}]"), row)?;
            if row.iter().all(|v| *v == 0.0) {
                return Err(ScenarioError::ZeroFace(i));
            }
        }
        if !t.b.iter().all(|v| v.is_finite()) {
            return Err(ScenarioError::TetrahedronOffsets);
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            fin3(&format!("obstacles[{i}].position"), &o.position)?;
            fin3(&format!("obstacles[{i}].velocity"), &o.velocity)?;
            pos(&format!("obstacles[{i}].scale"), o.scale)?;
            pos(&format!("obstacles[{i}].radius"), o.radius)?;
        }
        Ok(())
    }

    /// The `[mission]` table.
    fn validate_mission(&self) -> Result<(), ScenarioError> {
        let m = &self.mission;
        fin3("mission.leader_start", &m.leader_start)?;
        fin3("mission.target", &m.target)?;
        let nf = m.follower_starts.len();
        if m.follower_offsets.len() != nf || m.takeoff_delays.len() != nf {
            return Err(ScenarioError::FollowerCounts {
                starts: nf,
                offsets: m.follower_offsets.len(),
                delays: m.takeoff_delays.len(),
            });
        }
        for j in 0..nf {
            fin3(
                &format!("mission.follower_starts[{j}]"),
                &m.follower_starts[j],
            )?;
            fin3(
                &format!("mission.follower_offsets[{j}]"),
                &m.follower_offsets[j],
            )?;
            nonneg(&format!("mission.takeoff_delays[{j}]"), m.takeoff_delays[j])?;
        }
        pos("mission.duration", m.duration)?;
        fin3("mission.area_min", &m.area_min)?;
        fin3("mission.area_max", &m.area_max)?;
        if !(0..3).all(|a| m.area_min[a] < m.area_max[a]) {
            return Err(ScenarioError::AreaOrder {
                min: m.area_min,
                max: m.area_max,
            });
        }
        if m.duration / self.lower.ts > 1e8 {
            return Err(ScenarioError::DurationTooLong);
        }
        Ok(())
    }

    /// The potential-field planner, the figures of merit and the identification.
    fn validate_settings(&self) -> Result<(), ScenarioError> {
        let p = &self.potential;
        nonneg("potential.k_t", p.k_t)?;
        pos("potential.r_q", p.r_q)?;
        nonneg("potential.k_ca", p.k_ca)?;
        nonneg("potential.k_oa", p.k_oa)?;
        nonneg("potential.k_sav", p.k_sav)?;
        pos("potential.z_max", p.z_max)?;
        let mt = &self.metrics;
        if mt.first_sample > mt.last_sample {
            return Err(ScenarioError::MetricsWindow);
        }
        pos("metrics.target_tolerance", mt.target_tolerance)?;
        pos(
            "metrics.vehicle_collision_distance",
            mt.vehicle_collision_distance,
        )?;
        let id = &self.identify;
        if id.steps < 3 || id.steps > 1_000_000 {
            return Err(ScenarioError::IdentifySteps(id.steps));
        }
        pos("identify.amplitude", id.amplitude)?;
        if let Some(fit) = &self.identified {
            for (n, a) in [("x", fit.x), ("y", fit.y), ("z", fit.z)] {
                if !(a.alpha.is_finite() && a.beta.is_finite() && a.rmse.is_finite()) {
                    return Err(ScenarioError::IdentifiedNotFinite(n));
                }
            }
        }
        Ok(())
    }

    /// The geometric rules of [`validate`](Self::validate), after the ranges: starts, target
    /// and obstacles in the mission box, no start or target inside an obstacle, no two starts
    /// overlapping.
    fn validate_placement(&self) -> Result<(), ScenarioError> {
        let (lo, hi) = (self.mission.area_min, self.mission.area_max);
        let in_box = |p: &Vec3| (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a]);
        let area = [lo, hi];
        let m = &self.mission;
        let starts: Vec<(String, Vec3)> = self
            .starts()
            .into_iter()
            .enumerate()
            .map(|(v, p)| (Self::start_key(v), p))
            .collect();
        let mut points = starts.clone();
        points.push(("mission.target".into(), m.target));
        for (name, p) in &points {
            if !in_box(p) {
                return Err(ScenarioError::OutsideArea {
                    name: name.clone(),
                    point: *p,
                    area,
                });
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            if !in_box(&o.position) {
                return Err(ScenarioError::OutsideArea {
                    name: format!("obstacles[{i}].position"),
                    point: o.position,
                    area,
                });
            }
            let end = [0, 1, 2].map(|a| o.position[a] + o.velocity[a] * m.duration);
            if !in_box(&end) {
                return Err(ScenarioError::ObstacleLeavesArea {
                    obstacle: i,
                    velocity: o.velocity,
                    duration: m.duration,
                    end,
                    area,
                });
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let Some(poly) = self.obstacle_polytope(i, &o.position) else {
                continue;
            };
            for (name, p) in &points {
                if poly.contains(p, INSIDE_TOL) {
                    return Err(ScenarioError::InsideObstacle {
                        name: name.clone(),
                        point: *p,
                        obstacle: i,
                        position: o.position,
                        scale: o.scale,
                    });
                }
            }
        }
        let dmin = self.metrics.vehicle_collision_distance;
        for a in 0..starts.len() {
            for b in a + 1..starts.len() {
                let (na, pa) = &starts[a];
                let (nb, pb) = &starts[b];
                let d = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
                if d < dmin {
                    return Err(ScenarioError::StartsOverlap {
                        first: na.clone(),
                        first_point: *pa,
                        second: nb.clone(),
                        second_point: *pb,
                        distance: d,
                        min: dmin,
                    });
                }
                for ((n1, p1), (n2, p2)) in [((na, pa), (nb, pb)), ((nb, pb), (na, pa))] {
                    if self.vehicle_polytope(p2).contains(p1, INSIDE_TOL) {
                        return Err(ScenarioError::InsideVehicle {
                            name: n1.to_string(),
                            point: *p1,
                            other: n2.to_string(),
                            other_point: *p2,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typos_and_bad_values_are_errors_with_location() {
        let e = Scenario::from_toml("[vehicle]\nmas = 1.0\n").unwrap_err();
        match e {
            ScenarioError::Parse { message, span } => {
                assert!(message.contains("mas"), "{message}");
                assert!(span.is_some());
            }
            other => panic!("{other:?}"),
        }
        let e = Scenario::from_toml("[lower]\ncontrol_horizon = 30\n").unwrap_err();
        assert!(e.to_string().contains("control_horizon"));
        let e = Scenario::from_toml("[hybrid]\nthyb = 1.1\n").unwrap_err();
        assert!(e.to_string().contains("multiple"));
        let e = Scenario::from_toml("[hybrid]\nabstraction = \"identified\"\n").unwrap_err();
        assert!(e.to_string().contains("identified"));
        let e = Scenario::from_toml("[mission]\ntakeoff_delays = [1.0]\n").unwrap_err();
        assert!(e.to_string().contains("takeoff_delays"));
        let e = Scenario::from_toml("[hybrid]\nmargin = -0.1\n").unwrap_err();
        assert!(e.to_string().contains("hybrid.margin"), "{e}");
        let sc = Scenario::from_toml("[hybrid]\nmargin = 0.5\n").unwrap();
        assert_eq!(sc.hybrid.margin, 0.5);
    }
}
