"""`hysc.compile` against `hysc compile --format json` on every model of models/: every key of
the JSON export, compared exactly (the arrays come through float64 bytes, the JSON through
shortest round-trip decimal text)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hysc
from conftest import MODELS, ROOT, cli_params_args, params_of, run_hysc

MATRICES = ["A", "B1", "B2", "B3", "C", "D1", "D2", "D3", "E1", "E2", "E3", "E4"]
VECTORS = ["B5", "D5", "E5", "xl", "xu", "ul", "uu", "yl", "yu", "dl", "du", "zl", "zu"]
COUNTS = ["nx", "nxr", "nxb", "nu", "nur", "nub", "ny", "nyr", "nyb", "nd", "nz", "ne"]
# the number of columns of each matrix, by the size keys
COLS = {"A": "nx", "B1": "nu", "B2": "nd", "B3": "nz", "C": "nx", "D1": "nu", "D2": "nd",
        "D3": "nz", "E1": "nu", "E2": "nd", "E3": "nz", "E4": "nx"}


def num(v: Any) -> float:
    """A JSON number of the export ("Inf", "-Inf", "NaN" as strings)."""
    if isinstance(v, str):
        return {"Inf": np.inf, "-Inf": -np.inf, "NaN": np.nan}[v]
    return float(v)


def json_matrix(j: dict, key: str) -> np.ndarray:
    rows = j[key]
    ncols = j[COLS[key]]
    return np.array([[num(v) for v in r] for r in rows], dtype=float).reshape(len(rows), ncols)


def assert_same(mld: hysc.MLD, j: dict) -> None:
    """Every key of the JSON export equals the MLD's attribute."""
    assert mld.name == j["name"]
    for k in COUNTS:
        assert getattr(mld, k) == j[k], k
        assert isinstance(getattr(mld, k), int)
    for k in MATRICES:
        got = getattr(mld, k)
        want = json_matrix(j, k)
        assert got.shape == want.shape, k
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=0, atol=0, err_msg=k)
    for k in VECTORS:
        want = np.array([num(v) for v in j[k]], dtype=float)
        np.testing.assert_allclose(getattr(mld, k), want, rtol=0, atol=0, err_msg=k)
    assert mld.names == j["names"]
    assert [(r.section, r.line, r.text, r.equality) for r in mld.rows] == [
        (r["section"], r["line"], r["text"], r["equality"]) for r in j["rows"]
    ]


@pytest.mark.parametrize("model", MODELS, ids=[m.stem for m in MODELS])
def test_every_model_matches_the_json_export(model: Path, hysc_bin: Path) -> None:
    out = run_hysc(hysc_bin, "compile", str(model.relative_to(ROOT)), "--format", "json",
                   *cli_params_args(model)).stdout
    j = json.loads(out)
    mld = hysc.compile(model, params=params_of(model))
    assert_same(mld, j)
    # the shapes follow the sizes
    assert mld.A.shape == (mld.nx, mld.nx) and mld.E3.shape == (mld.ne, mld.nz)
    # and the native export is the CLI's, byte for byte (both call compiler::export::json)
    assert mld.to_json() == out
    assert_same(hysc.MLD.from_json(out), j)


def test_parameters_with_vectors_change_the_shape(hysc_bin: Path) -> None:
    # README: seven obstacles by parameter values alone
    k = [0.5, 0.45, 0.31, 0.41, 0.5, 0.5, 0.5]
    out = run_hysc(hysc_bin, "compile", "models/uav_vehicle.hys", "--param", "M=7",
                   "--param", "k=[" + ";".join(map(str, k)) + "]").stdout
    mld = hysc.compile(ROOT / "models/uav_vehicle.hys", params={"M": 7, "k": np.array(k)})
    assert_same(mld, json.loads(out))
    base = hysc.compile(ROOT / "models/uav_vehicle.hys")
    assert mld.nx > base.nx
    assert "overrides" in mld.warnings


def test_tighten_matches_the_cli(hysc_bin: Path) -> None:
    out = run_hysc(hysc_bin, "compile", "models/heater.hys", "--tighten").stdout
    mld = hysc.compile(str(ROOT / "models/heater.hys"), tighten=True)
    assert_same(mld, json.loads(out))


def test_source_text_and_path_give_the_same_mld() -> None:
    path = ROOT / "models/pwa_bm99.hys"
    a = hysc.compile(path)
    b = hysc.compile(path.read_text())
    for k in MATRICES + VECTORS:
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


def test_step_is_the_mld_equations() -> None:
    m = hysc.compile(ROOT / "models/pwa_bm99.hys")
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, m.nx), rng.uniform(-1, 1, m.nu)
    d, z = rng.integers(0, 2, m.nd).astype(float), rng.uniform(-1, 1, m.nz)
    xn, y, viol = m.step(x, u, d, z)
    np.testing.assert_allclose(xn, m.A @ x + m.B1 @ u + m.B2 @ d + m.B3 @ z + m.B5, atol=1e-14)
    np.testing.assert_allclose(y, m.C @ x + m.D1 @ u + m.D2 @ d + m.D3 @ z + m.D5, atol=1e-14)
    slack = m.E1 @ u + m.E4 @ x + m.E5 - m.E2 @ d - m.E3 @ z
    assert viol == pytest.approx(max(0.0, float(-slack.min())), abs=1e-12)
    with pytest.raises(hysc.HyscError, match="x has 1 entries, expected 2"):
        m.step([0.0], u, d, z)
