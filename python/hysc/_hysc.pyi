"""Type stubs of the native module ``hysc._hysc`` (pyo3). Arrays cross as little-endian
float64 ``bytes`` (row-major, with their shape alongside) or as lists; ``hysc/__init__.py``
wraps them into numpy arrays. Configuration dicts take the keys of ``hysc mpc``'s TOML file."""

from typing import Any, Dict, List, Mapping, Optional, Tuple

class HyscError(Exception):
    """A user error: a model that does not parse or compile (the message is the rendered
    diagnostic), a bad configuration, a bad LP file, inconsistent sizes."""

class Mld:
    """A compiled MLD."""

    @staticmethod
    def from_json(text: str) -> Mld:
        """Read the JSON layout of ``hysc compile --format json``."""
    @property
    def name(self) -> str:
        """The SYSTEM's name."""
    @property
    def warnings(self) -> str:
        """The compiler's warnings, rendered (empty when none)."""
    def counts(self) -> List[Tuple[str, int]]:
        """``[(key, count)]`` for ``nx, nxr, nxb, nu, nur, nub, ny, nyr, nyb, nd, nz, ne``."""
    def matrices(self) -> List[Tuple[str, int, int, bytes]]:
        """``[(key, nrows, ncols, float64 bytes row-major)]`` for ``A, B1, ..., E4``."""
    def vectors(self) -> List[Tuple[str, bytes]]:
        """``[(key, float64 bytes)]`` for ``B5, D5, E5``, then ``xl, xu, ..., zu``."""
    def names(self) -> Dict[str, List[str]]:
        """Names of the entries of ``x, u, y, d, z``."""
    def rows(self) -> List[Tuple[str, int, str, bool]]:
        """``[(section, line, text, equality)]``, one per row of E."""
    def to_json(self) -> str:
        """The JSON export."""
    def to_text(self) -> str:
        """The text listing."""
    def step(
        self, x: List[float], u: List[float], d: List[float], z: List[float]
    ) -> Tuple[List[float], List[float], float]:
        """``(x(k+1), y(k), largest row violation)``."""

def compile(
    source: str, file: str, params: Optional[Mapping[str, Any]] = None, tighten: bool = False
) -> Mld:
    """Compile ``.hys`` source text (named ``file`` in diagnostics)."""

def check(
    source: str,
    file: str,
    params: Optional[Mapping[str, Any]] = None,
    samples: int = 200,
    seed: int = 1,
    max_nodes: int = 20000,
    tighten: bool = False,
) -> Tuple[bool, str]:
    """Compile and check; ``(passed, text of hysc check)``."""

def solve_lp(path: str, settings: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """Read and solve a CPLEX LP file; keys ``status, objective, best_bound, gap, x (bytes or
    None), nodes, qp_solves, qp_iterations, solve_time_s``."""

class Miqp:
    """A mixed-binary QP."""

    def __init__(self, name: str = "miqp") -> None: ...
    @staticmethod
    def from_lp(text: str) -> Tuple[Miqp, bool]:
        """``(problem, maximize)`` from CPLEX LP text."""
    @property
    def n(self) -> int:
        """Number of variables."""
    @property
    def m(self) -> int:
        """Number of rows."""
    @property
    def constant(self) -> float:
        """The constant objective term."""
    @constant.setter
    def constant(self, c: float) -> None: ...
    def var_names(self) -> List[str]:
        """Variable names."""
    def binaries(self) -> List[int]:
        """Indices of the binary variables."""
    def add_var(self, name: str, lb: float, ub: float) -> int:
        """Add a continuous variable."""
    def add_binary(self, name: str) -> int:
        """Add a binary variable."""
    def add_row(self, name: str, cols: List[int], vals: List[float], lo: float, hi: float) -> int:
        """Add ``lo <= sum vals[k] x[cols[k]] <= hi``."""
    def add_quadratic(self, i: int, j: int, v: float) -> None:
        """Add ``v`` to ``P_ij`` and ``P_ji``."""
    def add_linear(self, j: int, v: float) -> None:
        """Add ``v`` to ``q_j``."""
    def clear_objective(self) -> None:
        """Zero ``P``, ``q`` and ``c``."""
    def objective(self, x: List[float]) -> float:
        """The objective at ``x``."""
    def max_violation(self, x: List[float]) -> float:
        """The largest row or bound violation at ``x``."""
    def to_lp(self) -> str:
        """CPLEX LP text."""
    def solve(self, settings: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
        """Branch-and-bound; the keys of :func:`solve_lp`."""

class HybridMpc:
    """A hybrid MPC of eq. (13)."""

    def __init__(self, mld: Mld, config: Mapping[str, Any]) -> None: ...
    @property
    def horizon(self) -> int:
        """The horizon ``N``."""
    @property
    def first_output_step(self) -> int:
        """1 without feed-through, else 0."""
    def miqp(self) -> Miqp:
        """The MIQP as last posed."""
    def reset_hint(self) -> None:
        """Forget the warm start."""
    def solve(
        self, x0: List[float], u_prev: List[float], refs: Optional[Mapping[str, Any]] = None
    ) -> Dict[str, Any]:
        """One step; keys ``status, objective, steps, u, d, z, x, y (bytes), nodes,
        qp_iterations, gap, solve_time_s, presolve_infeasible``."""
    def closed_loop(
        self,
        x0: List[float],
        u0: List[float],
        steps: int,
        reference: Optional[Mapping[str, Any]] = None,
        hold: Optional[List[float]] = None,
    ) -> Dict[str, Any]:
        """The receding-horizon loop; keys ``steps, x, u, y, objective, solve_time_s (bytes),
        nodes, status, applied, final_x, fallbacks, infeasible, limited``."""
