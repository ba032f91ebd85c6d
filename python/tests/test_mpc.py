"""`hysc.HybridMpc`: the closed loop equals `hysc mpc`'s trajectory.csv, a plan satisfies the
MLD and its objective is eq. (13) recomputed here, configurations use the file's keys."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Dict, Tuple

import numpy as np
import pytest

import hysc
from conftest import ROOT, run_hysc, tomllib

RUN_KEYS = ("steps", "x0", "u0", "hold", "reference")


def split_config(path: Path) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """A `hysc mpc` file as (controller config, closed-loop keys)."""
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11")
    cfg = tomllib.loads(path.read_text())
    run = {k: cfg.pop(k) for k in RUN_KEYS if k in cfg}
    return cfg, run


@pytest.fixture(scope="module")
def bm99() -> hysc.MLD:
    return hysc.compile(ROOT / "models/pwa_bm99.hys")


def test_closed_loop_equals_the_cli(tmp_path: Path, hysc_bin: Path, bm99: hysc.MLD) -> None:
    cfg_file = ROOT / "models/pwa_bm99.mpc.toml"
    out = run_hysc(hysc_bin, "mpc", "models/pwa_bm99.hys", "--config", str(cfg_file),
                   "--out", str(tmp_path)).stdout
    with open(tmp_path / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    cfg, run = split_config(cfg_file)
    mpc = hysc.HybridMpc(bm99, cfg)
    res = mpc.closed_loop(run["x0"], run["steps"], u0=run["u0"], reference=run["reference"],
                          hold=run["hold"])
    assert len(rows) == run["steps"] == res.x.shape[0]
    cli_x = np.array([[float(r[n]) for n in bm99.names["x"]] for r in rows])
    cli_u = np.array([[float(r[n]) for n in bm99.names["u"]] for r in rows])
    cli_y = np.array([[float(r[n]) for n in bm99.names["y"]] for r in rows])
    np.testing.assert_allclose(res.x, cli_x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.u, cli_u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.y, cli_y, rtol=0, atol=1e-12)
    assert res.status == [r["status"] for r in rows]
    assert res.applied == [r["applied"] for r in rows]
    assert res.nodes.tolist() == [int(r["nodes"]) for r in rows]
    assert res.fallbacks == 0 and res.infeasible == 0
    # the posed MIQP is the one the CLI reports
    p = mpc.miqp()
    assert f"MIQP {p.n} variables ({len(p.binaries)} binary), {p.m} rows" in out


def eq13(mld: hysc.MLD, plan: hysc.Plan, x0, u_prev, r: float) -> float:
    """eq. (13) of pwa_bm99.mpc.toml's weights (qy 1, qu 0.01, qdu 0.1, qx diag(0.1, 0)),
    outputs at y(1)..y(N) (no feed-through), simulated here from the plan on the MLD."""
    x, up, cost = np.array(x0, float), np.array(u_prev, float), 0.0
    for j in range(plan.u.shape[0]):
        u, d, z = plan.u[j], plan.d[j], plan.z[j]
        xn, _, viol = mld.step(x, u, d, z)
        assert viol <= 1e-6
        np.testing.assert_allclose(xn, plan.x[j + 1], atol=1e-9)
        y1 = mld.C @ xn + mld.D5
        cost += float((y1[0] - r) ** 2) + 0.01 * float(u @ u) + 0.1 * float((u - up) @ (u - up))
        cost += 0.1 * float(xn[0] ** 2)
        x, up = xn, u
    return cost


def test_plan_satisfies_the_mld_and_eq13(bm99: hysc.MLD) -> None:
    cfg, _ = split_config(ROOT / "models/pwa_bm99.mpc.toml")
    mpc = hysc.HybridMpc(bm99, cfg)
    assert mpc.horizon == 4 and mpc.first_output_step == 1
    for x0 in ([1.0, 1.0], [-0.5, 0.3], [0.2, -0.9]):
        plan = mpc.solve(x0, [0.0], {"y": [0.5]})
        assert plan.status == "optimal" and plan.has_plan
        assert plan.u.shape == (4, 1) and plan.x.shape == (5, 2) and plan.y.shape == (4, 1)
        assert plan.d.shape == (4, bm99.nd) and plan.z.shape == (4, bm99.nz)
        np.testing.assert_array_equal(plan.x[0], x0)
        assert plan.objective == pytest.approx(eq13(bm99, plan, x0, [0.0], 0.5), rel=1e-6)
        np.testing.assert_allclose(plan.y[:, 0], plan.x[1:, 1], atol=1e-12)  # y = x2
        # the increment bound of the configuration holds
        assert np.all(np.abs(np.diff(np.concatenate([[0.0], plan.u[:, 0]]))) <= 0.8 + 1e-9)
    # a reference per step equals the constant one when its rows are equal
    a = mpc.solve([1.0, 1.0], [0.0], {"y": [[0.5]] * 4})
    mpc.reset_hint()
    b = mpc.solve([1.0, 1.0], [0.0], {"y": np.array([0.5])})
    assert a.objective == pytest.approx(b.objective, rel=1e-9)


def test_kwargs_inf_bounds_and_infeasible_terminal(bm99: hysc.MLD) -> None:
    mpc = hysc.HybridMpc(bm99, horizon=3, weights={"qy": [1.0], "qdu": [0.1]},
                         bounds={"u_min": [-math.inf], "u_max": [math.inf]},
                         solver={"time_limit_s": 5.0, "branching": "earliest"})
    assert mpc.solve([0.5, 0.5], [0.0]).status == "optimal"
    # x(N) = (5, 5) is out of reach from the origin with |u| <= 1
    trap = hysc.HybridMpc(bm99, horizon=2, weights={"qu": [1.0]},
                          terminal={"H": [[1, 0], [-1, 0]], "h": [-5, 5]})
    plan = trap.solve([0.0, 0.0], [0.0])
    assert plan.status == "infeasible" and not plan.has_plan
    assert plan.u.shape == (0, 1) and math.isnan(plan.objective)


def test_configuration_and_input_errors(bm99: hysc.MLD) -> None:
    with pytest.raises(hysc.HyscError, match="horizn"):
        hysc.HybridMpc(bm99, horizon=3, horizn=2)
    with pytest.raises(hysc.HyscError, match="steps"):
        hysc.HybridMpc(bm99, horizon=3, steps=10)  # a closed-loop key, not the controller's
    with pytest.raises(hysc.HyscError, match="qy"):
        hysc.HybridMpc(bm99, horizon=3, weights={"qy": [1.0, 2.0]})
    with pytest.raises(hysc.HyscError, match="horizon"):
        hysc.HybridMpc(bm99, {"weights": {"qy": [1.0]}})
    with pytest.raises(hysc.HyscError, match="pseudocost"):
        hysc.HybridMpc(bm99, horizon=3, solver={"branching": "depth"})
    mpc = hysc.HybridMpc(bm99, horizon=3, weights={"qy": [1.0]})
    with pytest.raises(hysc.HyscError, match="x0 has 1 entries"):
        mpc.solve([1.0], [0.0])
    with pytest.raises(hysc.HyscError, match="reference y"):
        mpc.solve([1.0, 1.0], [0.0], {"y": [[0.5], [0.5]]})  # 2 rows, horizon 3
    with pytest.raises(hysc.HyscError, match="refs"):
        mpc.solve([1.0, 1.0], [0.0], {"w": [0.5]})
    with pytest.raises(TypeError, match=r"weights\.qy\[0\]"):
        hysc.HybridMpc(bm99, horizon=3, weights={"qy": [object()]})
    deep: list = [1.0]
    for _ in range(100):
        deep = [deep]
    with pytest.raises(TypeError, match="levels deep"):
        hysc.HybridMpc(bm99, horizon=3, weights={"qy": deep})
