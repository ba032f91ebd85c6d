"""Errors raise `hysc.HyscError` whose message is the diagnostic the CLI prints."""

from __future__ import annotations

from pathlib import Path

import pytest

import hysc
from conftest import ROOT, run_hysc

BAD_PARSE = """SYSTEM bad {
 INTERFACE { STATE { REAL x [0, 1]; } }
 IMPLEMENTATON { CONTINUOS { x = x + 1; } }
}
"""

BAD_COMPILE = """SYSTEM bad {
  INTERFACE { STATE { REAL x [0, 1]; } }
  IMPLEMENTATION { CONTINUOUS { x = y + 1; } }
}
"""


def test_is_an_exception() -> None:
    assert issubclass(hysc.HyscError, Exception)


@pytest.mark.parametrize("text, stage", [(BAD_PARSE, "parsing"), (BAD_COMPILE, "compiling")])
def test_malformed_model_raises_with_the_rendered_diagnostic(
    tmp_path: Path, hysc_bin: Path, text: str, stage: str
) -> None:
    f = tmp_path / "bad.hys"
    f.write_text(text)
    with pytest.raises(hysc.HyscError) as e:
        hysc.compile(f)
    msg = str(e.value)
    assert f"{f}:3:" in msg  # file:line:col of the offending item
    assert f"found while {stage}" in msg
    assert "\x1b[" not in msg  # no colour
    cli = run_hysc(hysc_bin, "compile", str(f), check=False)
    assert cli.returncode == 1
    assert msg.strip() == cli.stderr.strip()
    # check() raises the same way
    with pytest.raises(hysc.HyscError, match="found while"):
        hysc.check(f)


def test_source_text_is_named_string() -> None:
    with pytest.raises(hysc.HyscError, match=r"<string>:3:\d+"):
        hysc.compile(BAD_COMPILE)


def test_missing_file_and_missing_parameter() -> None:
    with pytest.raises(hysc.HyscError, match="cannot read"):
        hysc.compile("no/such/model.hys")
    with pytest.raises(hysc.HyscError, match="Ts"):
        hysc.compile(ROOT / "models/dc_motor_sat.hys")
    with pytest.raises(hysc.HyscError, match="parameter `Ts`"):
        hysc.compile(ROOT / "models/dc_motor_sat.hys", params={"Ts": "fast"})
    with pytest.raises(hysc.HyscError, match="finite"):
        hysc.compile(ROOT / "models/dc_motor_sat.hys", params={"Ts": float("nan")})
    m = hysc.compile(ROOT / "models/dc_motor_sat.hys", params={"Ts": 0.1})
    assert m.nx > 0
