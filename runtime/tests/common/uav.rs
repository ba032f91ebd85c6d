//! The UAV hybrid MPC fixture: models/uav_vehicle.hys compiled with the model's own parameter
//! values and posed as runtime/examples/hybrid_uav_bench.rs poses it (N = 10, `qy` = 0.01 I,
//! `qu` = 0.1 I, `qz` = 10 I, the target (35, 35, 6); the obstacles' right-hand sides from their
//! positions, the neighbours at the followers' offsets). The example includes this file too
//! (`#[path]`), for the constants, [`load_mld`] and [`state`].

use compiler::mld::Mld;
use runtime::mpc::hybrid::{HybridConfig, HybridMpc, Reference, References, Weight, Weights};

pub const A_OBS: [[f64; 3]; 4] = [
    [0.0, 0.0, -1.0],
    [0.0, -3.0, 1.0],
    [-3.0, 0.0, 1.0],
    [1.0, 1.0, 1.0 / 3.0],
];
pub const B_OBS: [f64; 4] = [0.0, 0.0, 0.0, 2.5];
pub const K: [f64; 6] = [0.5, 5.0 / 11.0, 5.0 / 16.0, 11.0 / 27.0, 0.5, 0.5];
pub const P_OBS: [[f64; 3]; 4] = [
    [6.0, 4.6, 0.0],
    [11.5, 12.9, 1.0],
    [19.0, 17.6, 1.6],
    [25.2, 26.7, 3.3],
];
pub const G0: [f64; 3] = [5.0 / 6.0, 5.0 / 6.0, 5.0 / 8.0];
pub const TARGET: [f64; 3] = [35.0, 35.0, 6.0];
pub const OFFSETS: [[f64; 3]; 2] = [[6.0, 1.0, 0.0], [1.0, 6.0, 0.0]];

pub fn load_mld() -> Mld {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/uav_vehicle.hys");
    let src = std::fs::read_to_string(path).expect("models/uav_vehicle.hys");
    compiler::compile_source(&src, path, &compiler::Options::default())
        .expect("uav_vehicle.hys compiles")
        .mld
}

pub fn idx(m: &Mld, name: &str) -> usize {
    m.names
        .x
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("state {name}"))
}

/// C_i = B_obs + A_obs k_i p_i.
pub fn c_of(k: f64, p: [f64; 3]) -> [f64; 4] {
    let mut c = [0.0; 4];
    for j in 0..4 {
        c[j] = B_OBS[j] + k * (0..3).map(|a| A_OBS[j][a] * p[a]).sum::<f64>();
    }
    c
}

/// The measured state: position, obstacle data, previous desired position, `dprev` from the
/// position.
pub fn state(m: &Mld, p: [f64; 3], pd: [f64; 3]) -> Vec<f64> {
    let mut x = vec![0.0; m.nx];
    let mut cs = Vec::new();
    for (i, &po) in P_OBS.iter().enumerate() {
        cs.push(c_of(K[i], po));
    }
    for off in OFFSETS {
        // neighbour centroid at p - offset; reference point = centroid - g0 / k
        let c: Vec<f64> = (0..3).map(|a| p[a] - off[a] - G0[a] / K[4]).collect();
        cs.push(c_of(K[4], [c[0], c[1], c[2]]));
    }
    for a in 0..3 {
        x[idx(m, &format!("p({})", a + 1))] = p[a];
        x[idx(m, &format!("pd({})", a + 1))] = pd[a];
    }
    for (i, c) in cs.iter().enumerate() {
        for j in 0..4 {
            x[idx(m, &format!("C({},{})", i + 1, j + 1))] = c[j];
            let lhs = K[i] * (0..3).map(|a| A_OBS[j][a] * p[a]).sum::<f64>();
            x[idx(m, &format!("dprev({},{})", i + 1, j + 1))] = f64::from(u8::from(lhs <= c[j]));
        }
    }
    x
}

/// The UAV hybrid MPC (one compile, posed at many states).
pub struct Uav {
    m: Mld,
    mpc: HybridMpc,
}

pub fn new() -> Uav {
    let m = load_mld();
    let cfg = HybridConfig {
        horizon: 10,
        weights: Weights {
            qy: Some(Weight::Diag(vec![0.01; 3])),
            qu: Some(Weight::Diag(vec![0.1; 3])),
            qz: Some(Weight::Diag(vec![10.0; 4])),
            ..Default::default()
        },
        ..Default::default()
    };
    let mpc = HybridMpc::new(&m, cfg).expect("hybrid MPC");
    Uav { m, mpc }
}

impl Uav {
    /// The MIQP posed at position `p` (previous desired position `pd`, previous input 0);
    /// `None` when the state itself violates a constraint.
    pub fn posed(&mut self, p: [f64; 3], pd: [f64; 3]) -> Option<runtime::miqp::Miqp> {
        let refs = References {
            y: Some(Reference::Constant(TARGET.to_vec())),
            ..Default::default()
        };
        let x0 = state(&self.m, p, pd);
        let u0 = vec![0.0; self.m.nu];
        let failed = self.mpc.pose(&x0, &u0, &refs).expect("posed");
        failed.is_none().then(|| self.mpc.miqp().clone())
    }
}
