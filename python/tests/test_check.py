"""`hysc.check` prints what `hysc check` prints (same samples and seed: deterministic)."""

from __future__ import annotations

from pathlib import Path

import hysc
from conftest import ROOT, run_hysc


def test_check_matches_the_cli(hysc_bin: Path) -> None:
    for model in ["models/heater.hys", "models/pwa_bm99.hys"]:
        cli = run_hysc(hysc_bin, "check", model, "--samples", "30", "--seed", "3").stdout
        rep = hysc.check(model, samples=30, seed=3)
        assert rep.passed and bool(rep)
        assert rep.text == cli
        assert rep.summary.startswith("check: PASS")


def test_check_with_parameters() -> None:
    rep = hysc.check(ROOT / "models/dc_motor_sat.hys", params={"Ts": 0.1}, samples=20)
    assert rep.passed, rep.text
