"""hysc from Python: compile HYSDEL-style hybrid models (``.hys``) to MLD form, check them,
solve mixed-binary QPs with hysc's own branch-and-bound, and run hybrid MPC.

Everything here calls the Rust library through the native module ``hysc._hysc``; this layer
only turns its data into numpy arrays and typed result objects.

>>> import hysc
>>> mld = hysc.compile("models/pwa_bm99.hys")
>>> mld.nx, mld.nd, mld.A.shape
(2, 1, (2, 2))

Errors on user input raise :class:`HyscError`; for a model its message is the rendered
diagnostic, exactly as the ``hysc`` command prints it (without colour).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _hysc
from ._hysc import HyscError

__all__ = [
    "HyscError",
    "MLD",
    "RowSource",
    "CheckReport",
    "Miqp",
    "MiqpResult",
    "HybridMpc",
    "Plan",
    "ClosedLoop",
    "compile",
    "check",
    "solve_lp",
]

__version__ = "0.1.0"

Model = Union[str, "os.PathLike[str]"]
ParamValue = Union[float, int, bool, Sequence[float], Sequence[Sequence[float]], np.ndarray]
ArrayLike = Union[Sequence[float], np.ndarray]

#: Matrix keys of the MLD, in the JSON export's order.
MATRICES = ("A", "B1", "B2", "B3", "C", "D1", "D2", "D3", "E1", "E2", "E3", "E4")
#: Vector keys: the constant terms, then the bounds.
VECTORS = ("B5", "D5", "E5", "xl", "xu", "ul", "uu", "yl", "yu", "dl", "du", "zl", "zu")
#: Size keys.
COUNTS = ("nx", "nxr", "nxb", "nu", "nur", "nub", "ny", "nyr", "nyb", "nd", "nz", "ne")


def _vec(b: bytes) -> np.ndarray:
    """A float64 vector from the native module's little-endian bytes (a writable copy)."""
    return np.frombuffer(b, dtype="<f8").astype(np.float64)


def _mat(b: bytes, nrows: int, ncols: int) -> np.ndarray:
    """A float64 ``nrows x ncols`` matrix from row-major bytes (shape kept when empty)."""
    return _vec(b).reshape(nrows, ncols)


def _floats(v: Optional[ArrayLike], what: str) -> List[float]:
    """A flat list of floats from a vector-like value."""
    if v is None:
        return []
    a = np.asarray(v, dtype=np.float64)
    if a.ndim > 1:
        raise HyscError(f"{what} must be a vector, got shape {a.shape}")
    return [float(x) for x in a.ravel()]


def _load(model: Model) -> Tuple[str, str]:
    """``(source, name)`` of a model given as a path or as source text.

    A ``PathLike`` is always a path; a ``str`` is source text when it contains a newline or a
    ``{`` (every model has both), otherwise a path.
    """
    if isinstance(model, os.PathLike) or ("\n" not in model and "{" not in model):
        path = os.fspath(model)
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError as e:
            raise HyscError(f"cannot read {path}: {e.strerror}") from None
        try:
            return data.decode("utf-8"), path
        except UnicodeDecodeError as e:
            raise HyscError(f"{path}: the file is not valid UTF-8 (byte {e.start})") from None
    return model, "<string>"


@dataclass(frozen=True)
class RowSource:
    """Where a row of ``E`` came from: the section, 1-based line and readable item text, and
    whether the row is one half of an equality (the two halves are consecutive)."""

    section: str
    line: int
    text: str
    equality: bool


class MLD:
    """A compiled Mixed Logical Dynamical system, with HYSDEL 2's names::

        x(k+1) = A x + B1 u + B2 d + B3 z + B5
        y(k)   = C x + D1 u + D2 d + D3 z + D5
        E2 d + E3 z <= E1 u + E4 x + E5

    Attributes are those of ``hysc compile --format json``: the matrices ``A`` ... ``E4``
    (2-D float64 arrays; an empty one keeps its shape), the vectors ``B5, D5, E5``, the bounds
    ``xl, xu, ul, uu, yl, yu, dl, du, zl, zu`` (``inf`` where unbounded), the sizes ``nx, nxr,
    nxb, nu, nur, nub, ny, nyr, nyb, nd, nz, ne`` (ints), ``names`` (a dict of lists for
    ``x, u, y, d, z``) and ``rows`` (one :class:`RowSource` per row of ``E``).
    """

    name: str
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    B3: np.ndarray
    B5: np.ndarray
    C: np.ndarray
    D1: np.ndarray
    D2: np.ndarray
    D3: np.ndarray
    D5: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    E3: np.ndarray
    E4: np.ndarray
    E5: np.ndarray
    xl: np.ndarray
    xu: np.ndarray
    ul: np.ndarray
    uu: np.ndarray
    yl: np.ndarray
    yu: np.ndarray
    dl: np.ndarray
    du: np.ndarray
    zl: np.ndarray
    zu: np.ndarray
    nx: int
    nxr: int
    nxb: int
    nu: int
    nur: int
    nub: int
    ny: int
    nyr: int
    nyb: int
    nd: int
    nz: int
    ne: int
    names: Dict[str, List[str]]
    rows: List[RowSource]
    warnings: str

    def __init__(self, native: _hysc.Mld) -> None:
        """Wrap a native MLD (use :func:`compile` or :meth:`from_json` to make one)."""
        self._native = native
        self.name = native.name
        self.warnings = native.warnings
        for key, count in native.counts():
            setattr(self, key, int(count))
        for key, nrows, ncols, data in native.matrices():
            setattr(self, key, _mat(data, nrows, ncols))
        for key, data in native.vectors():
            setattr(self, key, _vec(data))
        self.names = {k: list(v) for k, v in native.names().items()}
        self.rows = [RowSource(s, line, t, eq) for (s, line, t, eq) in native.rows()]

    @staticmethod
    def from_json(text: str) -> "MLD":
        """Read the JSON layout of ``hysc compile --format json``."""
        return MLD(_hysc.Mld.from_json(text))

    def to_json(self) -> str:
        """The JSON export, byte for byte what ``hysc compile --format json`` writes."""
        return self._native.to_json()

    def to_text(self) -> str:
        """The listing of ``hysc compile --format text`` (named rows and columns)."""
        return self._native.to_text()

    def step(
        self, x: ArrayLike, u: ArrayLike, d: ArrayLike = (), z: ArrayLike = ()
    ) -> Tuple[np.ndarray, np.ndarray, float]:
        """One step of the MLD: ``(x(k+1), y(k), violation)``, where ``violation`` is the
        largest violation of the rows of ``E`` at ``(x, u, d, z)`` (0 when they hold)."""
        xn, y, viol = self._native.step(
            _floats(x, "x"), _floats(u, "u"), _floats(d, "d"), _floats(z, "z")
        )
        return np.array(xn, dtype=float), np.array(y, dtype=float), float(viol)

    def __repr__(self) -> str:
        return (
            f"MLD({self.name!r}: nx={self.nx}, nu={self.nu}, ny={self.ny}, "
            f"nd={self.nd}, nz={self.nz}, ne={self.ne})"
        )


def compile(
    model: Model, params: Optional[Mapping[str, ParamValue]] = None, *, tighten: bool = False
) -> MLD:
    """Compile a ``.hys`` model (a path, or the source text itself) to its MLD.

    ``params`` gives parameter values as ``hysc compile --param`` does: a number or bool, a
    1-D sequence (a column vector) or a 2-D one (a matrix, one row per inner sequence); a
    value replaces the model's, shape included. ``tighten`` tightens big-M constants by LP
    (``--tighten``). Warnings are kept, rendered, in :attr:`MLD.warnings`.

    Raises :class:`HyscError` with the rendered diagnostics when the model does not compile.
    """
    source, name = _load(model)
    return MLD(_hysc.compile(source, name, dict(params) if params else None, tighten))


@dataclass(frozen=True)
class CheckReport:
    """The outcome of :func:`check`: ``passed``, and ``text``, what ``hysc check`` prints
    (its last line ``check: PASS ...`` or ``check: FAIL ...``)."""

    passed: bool
    text: str

    @property
    def summary(self) -> str:
        """The last line of :attr:`text`."""
        return self.text.rstrip("\n").rsplit("\n", 1)[-1]

    def __bool__(self) -> bool:
        return self.passed


def check(
    model: Model,
    params: Optional[Mapping[str, ParamValue]] = None,
    *,
    samples: int = 200,
    seed: int = 1,
    max_nodes: int = 20000,
    tighten: bool = False,
) -> CheckReport:
    """Compile ``model`` and check on sampled states and inputs that its MLD means the model
    (``hysc check``, same options and defaults). A model that does not compile raises
    :class:`HyscError`; a failed check is ``CheckReport.passed == False``."""
    source, name = _load(model)
    passed, text = _hysc.check(
        source, name, dict(params) if params else None, samples, seed, max_nodes, tighten
    )
    return CheckReport(bool(passed), text)


@dataclass(frozen=True)
class MiqpResult:
    """The outcome of a branch-and-bound solve.

    ``status`` is one of ``"optimal"``, ``"infeasible"``, ``"time_limit"``, ``"node_limit"``,
    ``"unbounded"``, ``"numerical_error"`` (the strings of ``hysc solve --json``); ``x`` the
    incumbent (``None`` without one); ``objective`` its value (``nan`` without one);
    ``best_bound`` the proven bound; ``gap`` ``(objective - bound) / max(1, |objective|)``.
    """

    status: str
    objective: float
    x: Optional[np.ndarray]
    best_bound: float
    gap: float
    nodes: int
    qp_solves: int
    qp_iterations: int
    solve_time_s: float

    @staticmethod
    def _from(d: Dict[str, Any]) -> "MiqpResult":
        x = d["x"]
        return MiqpResult(
            status=d["status"],
            objective=float(d["objective"]),
            x=None if x is None else _vec(x),
            best_bound=float(d["best_bound"]),
            gap=float(d["gap"]),
            nodes=int(d["nodes"]),
            qp_solves=int(d["qp_solves"]),
            qp_iterations=int(d["qp_iterations"]),
            solve_time_s=float(d["solve_time_s"]),
        )


def solve_lp(path: Union[str, "os.PathLike[str]"], **settings: Any) -> MiqpResult:
    """Read a CPLEX LP file and solve it with hysc's branch-and-bound (``hysc solve``).
    Objective and bound are in the file's sense (a ``Maximize`` file gives the maximum).
    ``settings`` are those of :meth:`Miqp.solve`."""
    return MiqpResult._from(_hysc.solve_lp(os.fspath(path), settings or None))


_SENSES = {"<=": (-math.inf, 0.0), ">=": (0.0, math.inf), "==": (0.0, 0.0), "=": (0.0, 0.0)}


class Miqp:
    """A mixed-binary QP built variable by variable::

        min 1/2 x'Px + q'x + c   s.t.  lo <= a'x <= hi (rows),  lb <= x <= ub,  x_j in {0, 1}

    >>> p = hysc.Miqp()
    >>> x = p.add_var(-10, 10); b = p.add_binary()
    >>> p.add_row({x: 1.0, b: -5.0}, hi=0.0)        # x <= 5 b; the row's index
    0
    >>> p.set_objective(P=[[2, 0], [0, 0]], q=[-6, 1])
    >>> p.solve().x
    array([3., 1.])
    """

    def __init__(self, name: str = "miqp") -> None:
        """An empty problem named ``name`` (the name appears in LP files)."""
        self._p = _hysc.Miqp(name)

    @staticmethod
    def from_lp(text: str) -> "Miqp":
        """Read CPLEX LP text (a ``Maximize`` objective is stored negated: minimised)."""
        p = Miqp.__new__(Miqp)
        p._p, _ = _hysc.Miqp.from_lp(text)
        return p

    @property
    def n(self) -> int:
        """Number of variables."""
        return self._p.n

    @property
    def m(self) -> int:
        """Number of rows."""
        return self._p.m

    @property
    def var_names(self) -> List[str]:
        """Variable names, in order."""
        return self._p.var_names()

    @property
    def binaries(self) -> List[int]:
        """Indices of the binary variables."""
        return self._p.binaries()

    def add_var(self, lb: float = -math.inf, ub: float = math.inf, name: Optional[str] = None) -> int:
        """Add a continuous variable in ``[lb, ub]``; returns its index."""
        return self._p.add_var(name or f"x{self.n}", float(lb), float(ub))

    def add_binary(self, name: Optional[str] = None) -> int:
        """Add a binary variable; returns its index."""
        return self._p.add_binary(name or f"b{self.n}")

    def add_vars(
        self,
        count: int,
        lb: ArrayLike | float = -math.inf,
        ub: ArrayLike | float = math.inf,
        *,
        binary: bool = False,
        name: str = "x",
    ) -> np.ndarray:
        """Add ``count`` variables named ``name[0]``, ... (bounds scalar or per variable, ignored
        for binaries); returns their indices."""
        lbs = np.broadcast_to(np.asarray(lb, dtype=float), (count,))
        ubs = np.broadcast_to(np.asarray(ub, dtype=float), (count,))
        idx = [
            self.add_binary(f"{name}[{k}]") if binary else self.add_var(lbs[k], ubs[k], f"{name}[{k}]")
            for k in range(count)
        ]
        return np.array(idx, dtype=np.int64)

    def add_row(
        self,
        coeffs: Union[Mapping[int, float], Tuple[ArrayLike, ArrayLike]],
        lo: float = -math.inf,
        hi: float = math.inf,
        name: Optional[str] = None,
    ) -> int:
        """Add the row ``lo <= sum_j a_j x_j <= hi``; ``coeffs`` is ``{j: a_j}`` or
        ``(indices, values)``. Returns the row's index."""
        if isinstance(coeffs, Mapping):
            cols = [int(j) for j in coeffs.keys()]
            vals = [float(v) for v in coeffs.values()]
        else:
            cols = [int(j) for j in np.asarray(coeffs[0]).ravel()]
            vals = _floats(coeffs[1], "row values")
        return self._p.add_row(name or f"r{self.m}", cols, vals, float(lo), float(hi))

    def add_constraint(
        self,
        coeffs: Union[Mapping[int, float], Tuple[ArrayLike, ArrayLike]],
        sense: str,
        rhs: float,
        name: Optional[str] = None,
    ) -> int:
        """Add ``a'x <= rhs``, ``a'x >= rhs`` or ``a'x == rhs`` (``sense`` one of ``"<="``,
        ``">="``, ``"=="``). Returns the row's index."""
        if sense not in _SENSES:
            raise HyscError(f"sense must be '<=', '>=' or '==', got {sense!r}")
        lo, hi = _SENSES[sense]
        return self.add_row(coeffs, lo + rhs, hi + rhs, name)

    def set_objective(
        self,
        P: Optional[ArrayLike | Sequence[Sequence[float]]] = None,
        q: Optional[ArrayLike] = None,
        c: float = 0.0,
    ) -> None:
        """Replace the objective by ``1/2 x'Px + q'x + c``: ``P`` a dense symmetric
        ``n x n`` matrix (positive semidefinite for a convex problem), ``q`` a length-``n``
        vector."""
        n = self.n
        Pm = None if P is None else np.asarray(P, dtype=float)
        if Pm is not None:
            if Pm.shape != (n, n):
                raise HyscError(f"P must be {n}x{n}, got shape {Pm.shape}")
            if not np.allclose(Pm, Pm.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(Pm).max(initial=0)))):
                raise HyscError("P must be symmetric")
        qv = _floats(q, "q")
        if q is not None and len(qv) != n:
            raise HyscError(f"q has {len(qv)} entries, expected {n}")
        self._p.clear_objective()
        if Pm is not None:
            for i, j in zip(*np.nonzero(np.triu(Pm))):
                self._p.add_quadratic(int(i), int(j), float(Pm[i, j]))
        for j, v in enumerate(qv):
            if v != 0.0:
                self._p.add_linear(j, v)
        self._p.constant = float(c)

    def add_quadratic(self, i: int, j: int, v: float) -> None:
        """Add ``v x_i x_j`` to the objective (``v/2 x_i^2`` when ``i == j``)."""
        self._p.add_quadratic(int(i), int(j), float(v))

    def add_linear(self, j: int, v: float) -> None:
        """Add ``v x_j`` to the objective."""
        self._p.add_linear(int(j), float(v))

    def objective(self, x: ArrayLike) -> float:
        """The objective at ``x``."""
        return self._p.objective(_floats(x, "x"))

    def max_violation(self, x: ArrayLike) -> float:
        """The largest violation of a row or a bound at ``x`` (binarity not included)."""
        return self._p.max_violation(_floats(x, "x"))

    def to_lp(self) -> str:
        """The problem in CPLEX LP format (what ``hysc solve`` reads)."""
        return self._p.to_lp()

    def solve(self, **settings: Any) -> MiqpResult:
        """Solve with hysc's branch-and-bound. ``settings`` take the keys of the ``[solver]``
        table of a ``hysc mpc`` configuration: ``time_limit_s``, ``node_limit``, ``abs_gap``,
        ``rel_gap``, ``branching`` (``"earliest"``, ``"most_fractional"``, ``"pseudocost"``),
        ``binary_regularization``, ``bound_rounds``."""
        return MiqpResult._from(self._p.solve(settings or None))

    def __repr__(self) -> str:
        return f"Miqp({self.n} variables ({len(self.binaries)} binary), {self.m} rows)"


def _rows(b: bytes, steps: int, dim: int) -> np.ndarray:
    """``steps x dim`` rows from the native module's bytes."""
    return _mat(b, steps, dim)


@dataclass(frozen=True)
class Plan:
    """One hybrid MPC step: ``status`` (as :class:`MiqpResult`), ``objective`` (eq. 13 at the
    plan, ``nan`` without one), the planned ``u``, ``d``, ``z`` (``N x nu`` ...), the
    predicted states ``x`` (``N+1 x nx``, ``x[0]`` the measured state) and the penalised
    outputs ``y`` (``N x ny``: ``y(1) .. y(N)`` without feed-through, i.e.
    ``HybridMpc.first_output_step == 1``, else ``y(0) .. y(N-1)``); empty (0 rows) without a
    plan."""

    status: str
    objective: float
    u: np.ndarray
    d: np.ndarray
    z: np.ndarray
    x: np.ndarray
    y: np.ndarray
    nodes: int
    qp_iterations: int
    gap: float
    solve_time_s: float
    presolve_infeasible: Optional[str] = None

    @property
    def has_plan(self) -> bool:
        """Whether the step found a plan (an incumbent)."""
        return self.u.shape[0] > 0


@dataclass(frozen=True)
class ClosedLoop:
    """A receding-horizon run with the MLD as the plant (``hysc mpc``): per step ``k`` the
    plant state ``x[k]``, the applied input ``u[k]``, the output ``y[k]``, the solve's
    ``status``, ``objective``, ``nodes``, ``solve_time_s`` and which input was ``applied``
    (``"plan"``, ``"shifted"``, ``"hold"``); ``final_x`` after the last step."""

    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    status: List[str]
    objective: np.ndarray
    nodes: np.ndarray
    solve_time_s: np.ndarray
    applied: List[str]
    final_x: np.ndarray
    fallbacks: int
    infeasible: int
    limited: int


class HybridMpc:
    """The hybrid MPC of eq. (13) on an MLD, posed once and re-solved per step.

    ``config`` (a dict, or keyword arguments) has the keys of a ``hysc mpc`` configuration
    file except the closed-loop ones: ``horizon`` (required), ``weights`` (``qy, qx,
    qx_terminal, qu, qdu, qz, qd``: a vector for a diagonal weight or a matrix),
    ``bounds`` (``u_min, u_max, du_min, du_max, x_min, x_max, y_min, y_max``), ``terminal``
    (``{"H": rows, "h": vector}``: ``H x(N) <= h``) and ``solver`` (as :meth:`Miqp.solve`,
    plus ``aux_regularization``). Unknown keys raise :class:`HyscError`.
    """

    def __init__(self, mld: MLD, config: Optional[Mapping[str, Any]] = None, **kwargs: Any) -> None:
        """Build the controller for ``mld``; ``kwargs`` are merged into ``config``."""
        cfg = dict(config or {})
        cfg.update(kwargs)
        self.mld = mld
        self._m = _hysc.HybridMpc(mld._native, cfg)

    @property
    def horizon(self) -> int:
        """The horizon ``N``."""
        return self._m.horizon

    @property
    def first_output_step(self) -> int:
        """The first penalised output step: 1 without feed-through (``y(1)..y(N)``), else 0."""
        return self._m.first_output_step

    def miqp(self) -> Miqp:
        """A copy of the MIQP as last posed (e.g. ``.to_lp()`` to inspect it)."""
        p = Miqp.__new__(Miqp)
        p._p = self._m.miqp()
        return p

    def reset_hint(self) -> None:
        """Forget the warm start (the previous plan's binaries, shifted)."""
        self._m.reset_hint()

    def solve(
        self,
        x0: ArrayLike,
        u_prev: Optional[ArrayLike] = None,
        refs: Optional[Mapping[str, Any]] = None,
    ) -> Plan:
        """Solve one step from the measured state ``x0`` and the previous input ``u_prev``
        (default 0). ``refs`` has keys ``y, x, u, z, d``: a vector (constant over the
        horizon) or ``N`` rows, one per penalised step."""
        m = self.mld
        up = _floats(u_prev, "u_prev") if u_prev is not None else [0.0] * m.nu
        r = self._m.solve(_floats(x0, "x0"), up, dict(refs) if refs else None)
        n = int(r["steps"])
        return Plan(
            status=r["status"],
            objective=float(r["objective"]),
            u=_rows(r["u"], n, m.nu),
            d=_rows(r["d"], n, m.nd),
            z=_rows(r["z"], n, m.nz),
            x=_rows(r["x"], n + 1 if n else 0, m.nx),
            y=_rows(r["y"], n, m.ny),
            nodes=int(r["nodes"]),
            qp_iterations=int(r["qp_iterations"]),
            gap=float(r["gap"]),
            solve_time_s=float(r["solve_time_s"]),
            presolve_infeasible=r["presolve_infeasible"],
        )

    def closed_loop(
        self,
        x0: ArrayLike,
        steps: int,
        *,
        u0: Optional[ArrayLike] = None,
        reference: Optional[Mapping[str, Any]] = None,
        hold: Optional[ArrayLike] = None,
    ) -> ClosedLoop:
        """Run ``steps`` receding-horizon steps with the MLD itself as the plant, exactly as
        ``hysc mpc`` does: ``reference`` has the keys of its ``[reference]`` table (a vector,
        or rows over closed-loop time with the last row held); ``u0`` the previous input at
        step 0 (default 0); ``hold`` the fallback input (default: the previous input)."""
        m = self.mld
        u_init = _floats(u0, "u0") if u0 is not None else [0.0] * m.nu
        r = self._m.closed_loop(
            _floats(x0, "x0"),
            u_init,
            int(steps),
            dict(reference) if reference else None,
            None if hold is None else _floats(hold, "hold"),
        )
        k = int(r["steps"])
        return ClosedLoop(
            x=_rows(r["x"], k, m.nx),
            u=_rows(r["u"], k, m.nu),
            y=_rows(r["y"], k, m.ny),
            status=list(r["status"]),
            objective=_vec(r["objective"]),
            nodes=np.array(r["nodes"], dtype=np.int64),
            solve_time_s=_vec(r["solve_time_s"]),
            applied=list(r["applied"]),
            final_x=np.array(r["final_x"], dtype=float),
            fallbacks=int(r["fallbacks"]),
            infeasible=int(r["infeasible"]),
            limited=int(r["limited"]),
        )
