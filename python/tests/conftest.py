"""Shared fixtures: the repository root, the `hysc` binary the tests compare against, and the
models of models/ with their parameter files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Dict, List, Optional

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODELS = sorted((ROOT / "models").glob("*.hys"))

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - CI runs 3.11
    tomllib = None


def hysc_binary() -> Path:
    """`HYSC_BIN`, or the debug build of the workspace (built here when missing)."""
    env = os.environ.get("HYSC_BIN")
    if env:
        return Path(env)
    exe = ROOT / "target" / "debug" / "hysc"
    if not exe.exists():
        subprocess.run(["cargo", "build", "-q", "-p", "hysc"], cwd=ROOT, check=True)
    return exe


@pytest.fixture(scope="session")
def hysc_bin() -> Path:
    return hysc_binary()


def run_hysc(exe: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the CLI from the repository root; text output, no colour."""
    env = dict(os.environ, NO_COLOR="1")
    r = subprocess.run([str(exe), *args], cwd=ROOT, capture_output=True, text=True, env=env)
    if check and r.returncode != 0:
        raise AssertionError(f"hysc {' '.join(args)} exited {r.returncode}:\n{r.stderr}")
    return r


def params_file(model: Path) -> Optional[Path]:
    """models/params/NAME.toml for models/NAME.hys, if there is one."""
    p = ROOT / "models" / "params" / f"{model.stem}.toml"
    return p if p.exists() else None


def params_of(model: Path) -> Optional[Dict[str, object]]:
    """The parameter values of the model's params file as a dict (for hysc.compile)."""
    p = params_file(model)
    if p is None:
        return None
    if tomllib is None:
        pytest.skip("tomllib needs Python 3.11")
    return tomllib.loads(p.read_text())


def cli_params_args(model: Path) -> List[str]:
    p = params_file(model)
    return ["--params", str(p)] if p else []
