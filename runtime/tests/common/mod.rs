//! Helpers shared by the runtime's integration tests (each test file says `mod common;` and
//! uses what it needs): Gaussian draws, the random MIQP generator, brute-force enumeration of
//! the binaries, and the UAV hybrid MPC fixture.
#![allow(dead_code, non_snake_case, clippy::needless_range_loop)]

pub mod brute;
pub mod random;
pub mod uav;

use rand::rngs::SmallRng;
use rand::Rng;

pub const INF: f64 = f64::INFINITY;

/// A standard normal draw (Box-Muller).
pub fn randn(rng: &mut SmallRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Largest violation of the rows and bounds of `p` at `x` (not integrality), relative to
/// `1 + |bound|`.
pub fn rel_violation(p: &runtime::miqp::Miqp, x: &[f64]) -> f64 {
    let mut worst: f64 = 0.0;
    let (lb, ub) = p.var_bounds();
    for j in 0..p.n() {
        worst = worst
            .max((lb[j] - x[j]) / (1.0 + lb[j].abs()))
            .max((x[j] - ub[j]) / (1.0 + ub[j].abs()));
    }
    for row in &p.rows {
        let ax: f64 = row.coeffs.iter().map(|&(j, v)| v * x[j]).sum();
        worst = worst
            .max((row.lo - ax) / (1.0 + row.lo.abs()))
            .max((ax - row.hi) / (1.0 + row.hi.abs()));
    }
    worst
}
