"""`hysc.solve_lp` and the `hysc.Miqp` builder: against `hysc solve --json` and against
brute-force enumeration of the binaries."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import hysc
from conftest import ROOT, run_hysc


def test_solve_lp_matches_the_cli(hysc_bin: Path) -> None:
    cli = json.loads(run_hysc(hysc_bin, "solve", "models/lp/small.lp", "--json").stdout)
    r = hysc.solve_lp(ROOT / "models/lp/small.lp")
    assert r.status == cli["status"] == "optimal"
    assert r.objective == pytest.approx(cli["objective"], rel=1e-12)
    assert r.nodes == cli["nodes"] and r.qp_solves == cli["qp_solves"]
    assert r.x is not None and r.x.shape == (hysc.Miqp.from_lp((ROOT / "models/lp/small.lp").read_text()).n,)


def test_solve_lp_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.lp"
    bad.write_text("Minimize\n obj: x +\nSubject To\nEnd\n")
    with pytest.raises(hysc.HyscError, match=r"bad\.lp:\d+:"):
        hysc.solve_lp(bad)
    with pytest.raises(hysc.HyscError, match="cannot read"):
        hysc.solve_lp(tmp_path / "missing.lp")


def random_binary_qp(rng: np.random.Generator, n: int, rows: int):
    """A pure-binary QP: P PSD, q, rows lo <= a'x <= hi."""
    G = rng.normal(size=(n, n))
    P = G @ G.T / n
    q = rng.normal(size=n) * 2
    A = rng.integers(-2, 3, size=(rows, n)).astype(float)
    lo = np.full(rows, -np.inf)
    hi = np.array([float(rng.integers(-1, 3)) for _ in range(rows)])
    return P, q, A, lo, hi


def brute_force(P, q, A, lo, hi):
    best, arg = math.inf, None
    for bits in itertools.product([0.0, 1.0], repeat=len(q)):
        x = np.array(bits)
        ax = A @ x
        if np.all(ax >= lo - 1e-9) and np.all(ax <= hi + 1e-9):
            v = 0.5 * x @ P @ x + q @ x
            if v < best:
                best, arg = v, x
    return best, arg


@pytest.mark.parametrize("seed", range(12))
def test_builder_equals_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 7
    P, q, A, lo, hi = random_binary_qp(rng, n, 3)
    p = hysc.Miqp(f"bf{seed}")
    idx = p.add_vars(n, binary=True, name="b")
    for r in range(A.shape[0]):
        p.add_row((idx, A[r]), lo=lo[r], hi=hi[r])
    p.set_objective(P=P, q=q, c=0.25)
    res = p.solve()
    best, _ = brute_force(P, q, A, lo, hi)
    if math.isinf(best):
        assert res.status == "infeasible" and res.x is None
        return
    assert res.status == "optimal"
    assert res.objective == pytest.approx(best + 0.25, rel=1e-6, abs=1e-6)
    assert res.x is not None
    assert np.all((res.x == 0.0) | (res.x == 1.0))
    assert p.max_violation(res.x) <= 1e-9
    assert p.objective(res.x) == pytest.approx(res.objective, abs=1e-9)


def test_mixed_problem_and_lp_round_trip(tmp_path: Path, hysc_bin: Path) -> None:
    # min x^2 - 6x + b  s.t. x <= 5 b, x in [-10, 10], b binary: x = 3, b = 1, objective -8
    p = hysc.Miqp("mixed")
    x = p.add_var(-10, 10, name="x")
    b = p.add_binary(name="b")
    p.add_constraint({x: 1.0, b: -5.0}, "<=", 0.0)
    p.set_objective(P=[[2.0, 0.0], [0.0, 0.0]], q=[-6.0, 1.0])
    r = p.solve(time_limit_s=5.0, branching="pseudocost")
    assert r.status == "optimal"
    np.testing.assert_allclose(r.x, [3.0, 1.0], atol=1e-7)
    assert r.objective == pytest.approx(-8.0, abs=1e-7)
    f = tmp_path / "mixed.lp"
    f.write_text(p.to_lp())
    cli = json.loads(run_hysc(hysc_bin, "solve", str(f), "--json").stdout)
    assert cli["status"] == "optimal" and cli["objective"] == pytest.approx(-8.0, abs=1e-7)
    q = hysc.Miqp.from_lp(p.to_lp())
    assert q.n == 2 and q.binaries == [1]
    assert q.solve().objective == pytest.approx(-8.0, abs=1e-7)
    # an equality forcing b = 0 leaves x <= 0: optimum at x = 0
    p.add_constraint({b: 1.0}, "==", 0.0)
    assert p.solve().objective == pytest.approx(0.0, abs=1e-7)
    p.add_constraint({x: 1.0}, ">=", 1.0)
    assert p.solve().status == "infeasible"


def test_settings_and_input_errors() -> None:
    p = hysc.Miqp()
    x = p.add_var(0, 1)
    with pytest.raises(hysc.HyscError, match="time_limt_s"):
        p.solve(time_limt_s=1.0)
    with pytest.raises(hysc.HyscError, match="most_fractional"):
        p.solve(branching="best")
    with pytest.raises(hysc.HyscError, match="hybrid MPC only"):
        p.solve(aux_regularization=1e-3)
    with pytest.raises(hysc.HyscError, match="node_limit"):
        p.solve(node_limit=0)
    with pytest.raises(hysc.HyscError, match="variable 5 does not exist"):
        p.add_row({5: 1.0}, hi=1.0)
    with pytest.raises(hysc.HyscError, match="does not exist"):
        p.add_linear(3, 1.0)
    with pytest.raises(hysc.HyscError, match="P must be 1x1"):
        p.set_objective(P=np.eye(2))
    with pytest.raises(hysc.HyscError, match="sense"):
        p.add_constraint({x: 1.0}, "<", 1.0)
    with pytest.raises(hysc.HyscError, match="not convex"):
        p.set_objective(P=[[-1.0]])
        p.solve()
