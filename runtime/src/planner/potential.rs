//! The potential-field planner (paper section 3, Table 2): the comparison planner of the upper
//! layer. Every `Thyb` each vehicle's position setpoint is `p_r = p + F` with
//! `F = F_t + F_ca + F_oa`:
//! - attraction to the target `t`: `F_t = K_t (t - p)`;
//! - repulsion from every other active vehicle (`K_ca`, `r_sav_min = 2 r_q`) and every obstacle
//!   sphere (`K_oa`, `r_sav_min = r_obs + r_q`): with `d` the vector from it to this vehicle,
//!   `K (1/|d| - 1/r_sav) d/|d|` inside `r_sav = r_sav_min + K_sav |p'|` (`p'` this vehicle's
//!   velocity), zero outside.
//!
//! Pure functions; [`potential_setpoint`] does not allocate.

use crate::scenario::{PotentialSettings, Scenario, Vec3};

/// Below this distance (m) the repulsion keeps the magnitude it has at this distance, so that it
/// stays bounded (at most `K (1/MIN_DISTANCE - 1/r_sav)`); at exactly zero distance it pushes
/// along `+z`.
pub const MIN_DISTANCE: f64 = 1e-3;

/// An obstacle as the potential-field planner sees it: a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldObstacle {
    /// Centre (m): the centroid of the obstacle's tetrahedron.
    pub centre: Vec3,
    /// Radius `r_obs` (m).
    pub radius: f64,
}

impl FieldObstacle {
    /// Obstacle `i` of the scenario with its reference point at `position`: the sphere of radius
    /// `obstacles[i].radius` centred on the centroid `position + c0 / k_i` of its tetrahedron
    /// (`c0` the centroid of the reference tetrahedron). `None` when there is no obstacle `i`.
    pub fn of_obstacle(sc: &Scenario, i: usize, position: &Vec3) -> Option<FieldObstacle> {
        let o = sc.obstacles.get(i)?;
        let c0 = sc.reference_centroid();
        Some(FieldObstacle {
            centre: [0, 1, 2].map(|a| position[a] + c0[a] / o.scale),
            radius: o.radius,
        })
    }
}

/// The spheres of all obstacles of the scenario, obstacle `i` with its reference point at
/// `positions[i]` (the measured positions; `positions` may be shorter than `sc.obstacles`, the
/// rest are left out).
pub fn field_obstacles(sc: &Scenario, positions: &[Vec3]) -> Vec<FieldObstacle> {
    let c0 = sc.reference_centroid();
    sc.obstacles
        .iter()
        .zip(positions)
        .map(|(o, p)| FieldObstacle {
            centre: [0, 1, 2].map(|a| p[a] + c0[a] / o.scale),
            radius: o.radius,
        })
        .collect()
}

fn norm(v: &Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The repulsive term `gain (1/|d| - 1/r_sav) d/|d|` for `|d| < r_sav`, zero otherwise; `d`
/// points from the repelling vehicle or obstacle to this vehicle. Below [`MIN_DISTANCE`] the
/// magnitude is held at its value there (direction `d/|d|`, `+z` when `d = 0`), so the result is
/// always finite for finite inputs.
pub fn repulsion(gain: f64, d: &Vec3, r_sav: f64) -> Vec3 {
    let n = norm(d);
    if n.is_nan() || n >= r_sav {
        return [0.0; 3];
    }
    let dir = if n > 0.0 {
        [d[0] / n, d[1] / n, d[2] / n]
    } else {
        [0.0, 0.0, 1.0]
    };
    let mag = gain * (1.0 / n.max(MIN_DISTANCE) - 1.0 / r_sav);
    if mag.is_nan() || mag <= 0.0 {
        return [0.0; 3]; // r_sav <= MIN_DISTANCE
    }
    dir.map(|c| c * mag)
}

/// The setpoint `p_r = p + F_t + F_ca + F_oa` of vehicle `me`.
///
/// `positions`, `velocities` and `active` are indexed by vehicle (`me` included); only the
/// velocity of `me` is used (it widens the safety radius `r_sav = r_sav_min + K_sav |p'|`).
/// Vehicles with `active[j] = false` (not yet taken off, say) do not repel; `me` never repels
/// itself. `target` is this vehicle's target (the leader's target, or the leader's position minus
/// the formation offset for a follower). Does not allocate.
///
/// # Panics
/// When `me` is out of range of `positions` or `velocities`.
pub fn potential_setpoint(
    s: &PotentialSettings,
    me: usize,
    positions: &[Vec3],
    velocities: &[Vec3],
    active: &[bool],
    target: &Vec3,
    obstacles: &[FieldObstacle],
) -> Vec3 {
    let p = positions[me];
    let speed = norm(&velocities[me]);
    let widen = s.k_sav * speed;
    let mut f = [0, 1, 2].map(|a| s.k_t * (target[a] - p[a]));
    let mut add = |g: Vec3| {
        for a in 0..3 {
            f[a] += g[a];
        }
    };
    let r_ca = 2.0 * s.r_q + widen;
    for (j, q) in positions.iter().enumerate() {
        if j == me || !active.get(j).copied().unwrap_or(false) {
            continue;
        }
        add(repulsion(
            s.k_ca,
            &[p[0] - q[0], p[1] - q[1], p[2] - q[2]],
            r_ca,
        ));
    }
    for o in obstacles {
        let r_oa = o.radius + s.r_q + widen;
        let c = &o.centre;
        add(repulsion(
            s.k_oa,
            &[p[0] - c[0], p[1] - c[1], p[2] - c[2]],
            r_oa,
        ));
    }
    [p[0] + f[0], p[1] + f[1], p[2] + f[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> PotentialSettings {
        PotentialSettings::default()
    }

    fn close(a: &Vec3, b: &Vec3, tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    #[test]
    fn pure_attraction() {
        let s = settings();
        let p = [1.0, 2.0, 3.0];
        let t = [11.0, -8.0, 5.0];
        let r = potential_setpoint(&s, 0, &[p], &[[0.5, 0.0, 0.0]], &[true], &t, &[]);
        let want = [1.0 + 0.15 * 10.0, 2.0 - 0.15 * 10.0, 3.0 + 0.15 * 2.0];
        assert!(close(&r, &want, 1e-12), "{r:?}");
        // at the target with nothing around, the setpoint is the position
        let r = potential_setpoint(&s, 0, &[t], &[[0.0; 3]], &[true], &t, &[]);
        assert_eq!(r, t);
    }

    #[test]
    fn one_obstacle_against_the_formula() {
        let s = settings();
        let p = [3.0, 4.0, 1.0];
        let o = FieldObstacle {
            centre: [1.0, 2.0, 0.0],
            radius: 2.5,
        };
        // target = p: only the repulsion remains
        let r = potential_setpoint(&s, 0, &[p], &[[0.0; 3]], &[true], &p, &[o]);
        let d = [2.0, 2.0, 1.0];
        let n = 3.0;
        let r_sav = 2.5 + 1.3;
        let mag = 40.0 * (1.0 / n - 1.0 / r_sav);
        let want = [0, 1, 2].map(|a| p[a] + mag * d[a] / n);
        assert!(close(&r, &want, 1e-12), "{r:?} vs {want:?}");
        // the push is away from the centre
        let f = [0, 1, 2].map(|a| r[a] - p[a]);
        assert!(f.iter().zip(&d).all(|(x, y)| x * y > 0.0));
        assert!((norm(&f) - mag).abs() < 1e-12);
    }

    #[test]
    fn zero_outside_the_safety_radius_and_speed_widens_it() {
        let s = settings();
        let o = FieldObstacle {
            centre: [0.0; 3],
            radius: 2.5,
        };
        let p = [4.0, 0.0, 0.0]; // r_sav_min = 3.8 < 4
        let r = potential_setpoint(&s, 0, &[p], &[[0.0; 3]], &[true], &p, &[o]);
        assert_eq!(r, p);
        // exactly on r_sav: zero too
        let p = [3.8, 0.0, 0.0];
        assert_eq!(repulsion(40.0, &p, 3.8), [0.0; 3]);
        // moving at 0.5 m/s: r_sav = 3.8 + 2 * 0.5 = 4.8 > 4
        let p = [4.0, 0.0, 0.0];
        let r = potential_setpoint(&s, 0, &[p], &[[0.0, 0.3, 0.4]], &[true], &p, &[o]);
        let mag = 40.0 * (1.0 / 4.0 - 1.0 / 4.8);
        assert!(close(&r, &[4.0 + mag, 0.0, 0.0], 1e-12), "{r:?}");
    }

    #[test]
    fn other_vehicles_repel_and_inactive_ones_are_ignored() {
        let s = settings();
        let pos = [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0, 1.0]];
        let vel = [[0.0; 3]; 3];
        let me = 0;
        let t = pos[me];
        // vehicle 1 at 2 m (inside 2 r_q = 2.6), vehicle 2 at 1 m but inactive
        let r = potential_setpoint(&s, me, &pos, &vel, &[true, true, false], &t, &[]);
        let mag = 10.0 * (1.0 / 2.0 - 1.0 / 2.6);
        assert!(close(&r, &[-mag, 0.0, 1.0], 1e-12), "{r:?}");
        // me inactive does not matter; all others inactive: pure attraction
        let r = potential_setpoint(&s, me, &pos, &vel, &[false, false, false], &t, &[]);
        assert_eq!(r, t);
        // a short `active` slice counts the missing vehicles as inactive
        let r = potential_setpoint(&s, me, &pos, &vel, &[true], &t, &[]);
        assert_eq!(r, t);
        // both active: the sum of the two pushes
        let r = potential_setpoint(&s, me, &pos, &vel, &[true; 3], &t, &[]);
        let mag2 = 10.0 * (1.0 / 1.0 - 1.0 / 2.6);
        assert!(close(&r, &[-mag, -mag2, 1.0], 1e-12), "{r:?}");
    }

    #[test]
    fn coincident_points_give_a_bounded_push_and_no_nan() {
        let s = settings();
        let pos = [[5.0, 5.0, 1.0], [5.0, 5.0, 1.0]];
        let vel = [[0.0; 3]; 2];
        let o = FieldObstacle {
            centre: [5.0, 5.0, 1.0],
            radius: 2.5,
        };
        let r = potential_setpoint(&s, 0, &pos, &vel, &[true, true], &pos[0], &[o]);
        assert!(r.iter().all(|x| x.is_finite()), "{r:?}");
        assert_eq!((r[0], r[1]), (5.0, 5.0));
        assert!(r[2] > 1.0, "pushed up: {r:?}");
        let bound = 10.0 / MIN_DISTANCE + 40.0 / MIN_DISTANCE;
        assert!(r[2] - 1.0 <= bound);
        // nearly coincident: the direction of d, the same bounded magnitude
        let g = repulsion(40.0, &[1e-9, 0.0, 0.0], 3.8);
        assert!(g[0] > 0.0 && g[1] == 0.0 && g[2] == 0.0);
        assert!((g[0] - 40.0 * (1.0 / MIN_DISTANCE - 1.0 / 3.8)).abs() < 1e-9);
        // a zero safety radius gives nothing, not a negative push
        assert_eq!(repulsion(40.0, &[0.0; 3], 0.0), [0.0; 3]);
    }

    #[test]
    fn obstacle_spheres_from_the_scenario() {
        let sc = Scenario::default();
        let ps: Vec<Vec3> = sc.obstacles.iter().map(|o| o.position).collect();
        let obs = field_obstacles(&sc, &ps);
        assert_eq!(obs.len(), 4);
        for (i, o) in obs.iter().enumerate() {
            let c = sc
                .obstacle_polytope(i, &ps[i])
                .unwrap()
                .vertex_centroid()
                .unwrap();
            assert!(close(&o.centre, &c, 1e-9));
            assert_eq!(o.radius, sc.obstacles[i].radius);
            assert_eq!(FieldObstacle::of_obstacle(&sc, i, &ps[i]), Some(*o));
        }
        assert_eq!(FieldObstacle::of_obstacle(&sc, 4, &ps[0]), None);
    }
}
