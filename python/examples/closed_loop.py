"""Hybrid MPC in closed loop on the piecewise-affine system of Bemporad & Morari (1999).

Compiles models/pwa_bm99.hys (x(k+1) = 0.8 R(+-pi/3) x + [0; 1] u, the rotation's sign
switching on x1 >= 0, |u| <= 1), builds the hybrid MPC of models/pwa_bm99.mpc.toml from
Python, runs it step by step with the MLD itself as the plant, and plots states, output and
reference, input and mode. Run from the repository root:

    python python/examples/closed_loop.py out/closed_loop.png [--steps 30]

Needs numpy and matplotlib (no display: the Agg backend writes the PNG).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hysc  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def reference(k: int) -> float:
    """The output reference: 0.5, then -0.5 from step 10 on."""
    return 0.5 if k < 10 else -0.5


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("png", type=Path, help="where to write the figure")
    ap.add_argument("--steps", type=int, default=30, help="closed-loop steps (default 30)")
    args = ap.parse_args()

    # %% Compile the model: every matrix of the MLD is a numpy array
    mld = hysc.compile(ROOT / "models" / "pwa_bm99.hys")
    print(mld)
    print("A =", mld.A.tolist(), " B3 =", mld.B3.tolist(), " u in", [float(mld.ul[0]), float(mld.uu[0])])

    # %% The controller: horizon 4, weights on y, u, du and x1, |du| <= 0.8
    mpc = hysc.HybridMpc(
        mld,
        horizon=4,
        weights={"qy": [1.0], "qu": [0.01], "qdu": [0.1], "qx": [0.1, 0.0]},
        bounds={"du_min": [-0.8], "du_max": [0.8]},
        solver={"time_limit_s": 10.0},
    )
    n = mpc.horizon

    # %% Closed loop: solve, apply the plan's first step to the MLD, repeat
    x, u_prev = np.array([1.0, 1.0]), np.zeros(mld.nu)
    xs, us, ys, ds, refs, ms = [], [], [], [], [], []
    for k in range(args.steps):
        # reference of the penalised outputs y(k+1)..y(k+N) (no feed-through in this model)
        r = [[reference(k + 1 + j)] for j in range(n)]
        plan = mpc.solve(x, u_prev, {"y": r})
        if not plan.has_plan:
            raise SystemExit(f"step {k}: {plan.status}")
        u, d, z = plan.u[0], plan.d[0], plan.z[0]
        x_next, y, violation = mld.step(x, u, d, z)
        assert violation <= 1e-6, violation
        xs.append(x)
        us.append(u)
        ys.append(y)
        ds.append(d)
        refs.append(reference(k))
        ms.append(plan.solve_time_s * 1e3)
        x, u_prev = x_next, u
    X, U, Y, D = map(np.array, (xs, us, ys, ds))
    t = np.arange(args.steps)
    print(f"{args.steps} steps, solve time median {np.median(ms):.3f} ms, max {max(ms):.3f} ms")
    print(f"final state x = {np.round(x, 4).tolist()}, y = {Y[-1, 0]:.4f} (reference {refs[-1]})")

    # %% Plot
    fig, ax = plt.subplots(4, 1, figsize=(7, 8), sharex=True, constrained_layout=True)
    ax[0].plot(t, X[:, 0], "o-", ms=3, label=mld.names["x"][0])
    ax[0].plot(t, X[:, 1], "s-", ms=3, label=mld.names["x"][1])
    ax[0].set_ylabel("state")
    ax[1].plot(t, Y[:, 0], "o-", ms=3, label="y = x(2)")
    ax[1].step(t, refs, "k--", where="post", label="reference")
    ax[1].set_ylabel("output")
    ax[2].step(t, U[:, 0], "C3", where="post", label="u")
    ax[2].axhline(mld.uu[0], color="gray", lw=0.8, ls=":")
    ax[2].axhline(mld.ul[0], color="gray", lw=0.8, ls=":")
    ax[2].set_ylabel("input")
    ax[3].step(t, D[:, 0], "C2", where="post", label="d = [x(1) >= 0]")
    ax[3].set_ylabel("mode")
    ax[3].set_yticks([0, 1])
    ax[3].set_xlabel("step k")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"hybrid MPC on {mld.name} (N = {n}), hysc from Python")
    args.png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
