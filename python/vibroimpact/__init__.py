"""vibroimpact: vibro-impact dynamics and impact-wear lifetime of loosely supported rods.

A finite-element Euler-Bernoulli beam between two-sided elastic stops under a harmonic load, and
the equivalent single-degree-of-freedom impact oscillator (paper: "Impact oscillations and wear
of loosely supported rod subject to harmonic load"; Table 1, eqs. 1-6, Appendix A).

This module drives the Rust library's own API (the extension ``vibroimpact._core``), not the
command line:

* a :class:`Model` is built from the scene keys of ``--set KEY=VALUE``
  (``Model("beam", {"contact.gap1": 1.2, "contacts.1.node": 2})``) or read from a scene file
  (:meth:`Model.from_scene`);
* every task is a method of the model (and a module-level function on the default model) taking
  the task's settings as keyword arguments: the fields of the scene's ``task`` object
  (``docs/scenes.md``), with the same names, defaults and refusals;
* each returns a :class:`Result` whose :meth:`Result.to_json` is the CLI's ``--json`` document
  for the same input and whose numeric arrays are numpy arrays (float64, int64, complex128).

Units: displacements in units of the gap ``X0`` (``contact.gap_m``), time ``tau = omega0 t``,
velocities ``dx/dtau``, frequencies ``omega = Omega / omega0`` (dimensionless) unless a field's
name says ``_rad_s``; the modes in rad/s.

Errors raise :class:`BadInput` (a ``ValueError``; the CLI's exit code 2) or
:class:`NumericalFailure` (a ``RuntimeError``; exit code 3) with the CLI's message. Long tasks
release the GIL and answer Ctrl-C with ``KeyboardInterrupt`` within a fraction of a second.
Nothing is written to disk unless ``write=True`` is given with the task's ``svg`` / ``csv`` /
``out`` paths.
"""

from __future__ import annotations

import json as _json
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

import numpy as np

from . import _core
from ._core import BadInput, NumericalFailure

__all__ = [
    "BadInput",
    "NumericalFailure",
    "Model",
    "Result",
    "ModesResult",
    "ExportResult",
    "SimulateResult",
    "OrbitResult",
    "ContinuationResult",
    "DiagramResult",
    "run_scene",
    "valid_keys",
    "set_table_memory",
    "table_rebuilds",
    "TASKS",
]

__version__ = "0.1.0"

#: The tasks: Python name -> the scene's ``task.kind``.
TASKS: Dict[str, str] = {
    "modes": "modes",
    "export": "export",
    "simulate": "simulate",
    "orbit": "orbit",
    "lyapunov": "lyapunov",
    "continuation": "continue",
    "curve": "curve",
    "diagram": "diagram",
    "map": "map",
    "trajectory": "trajectory",
    "psd": "psd",
    "wear": "wear",
    "manifold": "manifold",
    "basin": "basin",
    "random": "random",
    "montecarlo": "montecarlo",
    "calibrate": "calibrate",
}


def valid_keys() -> List[str]:
    """Every model key accepted by :class:`Model` (the CLI's ``--set`` keys), sorted."""
    return list(_core.valid_keys())


def set_table_memory(mib: Optional[int] = None) -> None:
    """Bound the contact-state tables of every integrator built from now on to ``mib`` MiB
    (16..=16384; the CLI's ``VIBROIMPACT_TABLE_MIB``). Until it is called, and again after
    ``set_table_memory(None)``, each task's integrators share 2 GiB, at least 256 MiB each
    (one integrator for ``simulate``, ``lyapunov``, ``psd``, ``random``; the pool's threads for
    the others), as the CLI's tasks do. A rod with many contact sites enters hundreds of
    states: a bound that holds them all builds each once. Time and memory change, never a
    result. Raises :class:`BadInput` outside the range."""
    _core.set_table_memory(None if mib is None else int(mib))


def table_rebuilds() -> Tuple[int, int]:
    """What the table bounds cost this process so far: ``(rebuilt, mib)``, the contact-state
    tables built again after a bound dropped them, and the MiB one integrator would have held
    with every state it entered kept (a :func:`set_table_memory` that large builds each state
    once). The CLI notes it on stderr from 100 rebuilds on."""
    n, mib = _core.table_rebuilds()
    return int(n), int(mib)


def _assignment(key: str, value: Any) -> str:
    """``KEY=VALUE`` as the CLI's ``--set`` reads it: strings bare, anything else as JSON."""
    if isinstance(value, str):
        return f"{key}={value}"
    if isinstance(value, (np.integer, np.floating)):
        value = value.item()
    return f"{key}={_json.dumps(value, allow_nan=True)}"


def _settings_json(kind: str, settings: Mapping[str, Any]) -> str:
    def plain(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (np.integer, np.floating, np.bool_)):
            return v.item()
        if isinstance(v, Mapping):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v

    doc = {"kind": kind}
    for k, v in settings.items():
        if k == "kind":
            raise BadInput("`kind` is chosen by the method; pass the task's settings only")
        doc[k] = plain(v)
    # NaN / infinity are written as JSON would not have them: serde then refuses the value.
    return _json.dumps(doc, allow_nan=True)


class Model:
    """A model: the default beam of Table 1 (or the s.d.o.f. of Appendix A) changed by scene keys.

    ``Model("beam", {"contact.gap1": 1.2, "contacts.1.node": 2})`` applies the keys in order and
    validates once, as the CLI's ``--set KEY=VALUE`` (:func:`valid_keys` lists them). Values are
    Python numbers, strings, booleans or ``None`` (JSON ``null``; ``"none"`` is read as the CLI
    reads it). ``kind`` is ``"beam"`` (FE beam, Section 2) or ``"sdof"`` (eq. A.1).

    Raises :class:`BadInput` naming the key and its allowed range.
    """

    def __init__(self, kind: str = "beam", keys: Optional[Mapping[str, Any]] = None) -> None:
        assignments = [_assignment("model", kind)]
        assignments += [_assignment(k, v) for k, v in (keys or {}).items()]
        self._cfg = _core.ModelConfig(assignments)
        #: The scene's task settings when read by :meth:`from_scene`, else ``None``.
        self.scene_task: Optional[Dict[str, Any]] = None
        #: The scene's description when read by :meth:`from_scene`, else ``""``.
        self.description: str = ""

    @classmethod
    def _of(cls, cfg: Any) -> "Model":
        m = cls.__new__(cls)
        m._cfg = cfg
        m.scene_task = None
        m.description = ""
        return m

    @classmethod
    def from_scene(cls, path: str) -> "Model":
        """The model of a scene file; its task's settings in :attr:`scene_task` (output paths
        resolved against the scene's directory) and :meth:`run_scene_task` runs it."""
        cfg, task, description = _core.read_scene(str(path))
        m = cls._of(cfg)
        m.scene_task = _json.loads(task)
        m.description = description
        return m

    def with_keys(self, keys: Mapping[str, Any]) -> "Model":
        """A copy with more scene keys applied (as the constructor)."""
        m = Model._of(self._cfg.with_sets([_assignment(k, v) for k, v in keys.items()]))
        return m

    @property
    def kind(self) -> str:
        """``"beam"`` or ``"sdof"``."""
        return self._cfg.kind

    def to_json(self) -> str:
        """The model as a scene's ``model`` object (every value, defaults included)."""
        return self._cfg.to_json()

    def __repr__(self) -> str:
        return f"Model({self.to_json()})"

    def run(
        self,
        kind: str,
        *,
        write: bool = False,
        progress: Optional[Callable[[int, int], Any]] = None,
        **settings: Any,
    ) -> "Result":
        """Run the task ``kind`` (a scene's ``task.kind``: ``"orbit"``, ``"continue"``, ...)
        with ``settings`` (the scene's ``task`` fields). With ``write=True`` the task's output
        files (``svg``, ``csv``, ``out``) are written, all or none; otherwise nothing is.
        ``progress``, if given, is called as ``progress(done, total)`` (the units of the task's
        progress line: periods, points, samples, or per mille of a range) at most ten times a
        second, from this thread; an exception it raises cancels the task and is raised."""
        doc, written = _core.run_task(self._cfg, _settings_json(kind, settings), write, progress)
        return _RESULTS.get(kind, Result)(kind, doc, list(written))

    def run_scene_task(self, *, write: bool = False) -> "Result":
        """Run the task of the scene this model was read from (:meth:`from_scene`): the
        document of ``vibroimpact run SCENE --json``."""
        if self.scene_task is None:
            raise BadInput("this model was not read from a scene (Model.from_scene)")
        s = dict(self.scene_task)
        kind = s.pop("kind")
        return self.run(kind, write=write, **s)

    # One method per task; docstrings in __init__.pyi and docs/python.md.
    def modes(self, **settings: Any) -> "ModesResult":
        """Eigenfrequencies of the beam without contact (Section 3.1), rad/s and ratios."""
        return self.run("modes", **settings)  # type: ignore[return-value]

    def export(self) -> "ExportResult":
        """The assembled matrices M, C, K (eq. 1), the load amplitudes f and the contact data."""
        return self.run("export")  # type: ignore[return-value]

    def simulate(self, **settings: Any) -> "SimulateResult":
        """Time integration (eq. 1 with the contact forces of eq. 2) from rest or ``initial``."""
        return self.run("simulate", **settings)  # type: ignore[return-value]

    def orbit(self, **settings: Any) -> "OrbitResult":
        """A periodic orbit by Newton on the Poincaré map, with its Floquet multipliers."""
        return self.run("orbit", **settings)  # type: ignore[return-value]

    def lyapunov(self, **settings: Any) -> "Result":
        """The largest Lyapunov exponent of the Poincaré map."""
        return self.run("lyapunov", **settings)

    def continuation(self, **settings: Any) -> "ContinuationResult":
        """A branch of periodic orbits in a parameter (task kind ``continue``)."""
        return self.run("continue", **settings)  # type: ignore[return-value]

    def curve(self, **settings: Any) -> "Result":
        """A located bifurcation followed in a second parameter."""
        return self.run("curve", **settings)

    def diagram(self, **settings: Any) -> "DiagramResult":
        """A brute-force bifurcation diagram (Fig. 2)."""
        return self.run("diagram", **settings)  # type: ignore[return-value]

    def map(self, **settings: Any) -> "Result":
        """A two-parameter map of the attractors (period map)."""
        return self.run("map", **settings)

    def trajectory(self, **settings: Any) -> "Result":
        """Contact-node phase portraits, time histories, stroboscopic clouds (Figs. 3-5, 10)."""
        return self.run("trajectory", **settings)

    def psd(self, **settings: Any) -> "Result":
        """The displacement PSD of the contact node (Fig. 6)."""
        return self.run("psd", **settings)

    def wear(self, **settings: Any) -> "Result":
        """Wear-driven gap evolution and lifetime along a stable orbit (Figs. 13-15, eq. 6)."""
        return self.run("wear", **settings)

    def manifold(self, **settings: Any) -> "Result":
        """Half-manifolds of a saddle and their homoclinic intersections (Figs. 19-20)."""
        return self.run("manifold", **settings)

    def basin(self, **settings: Any) -> "Result":
        """Basins of attraction by brute force, the stable manifold overlaid."""
        return self.run("basin", **settings)

    def random(self, **settings: Any) -> "Result":
        """One long run under a random load and its statistics."""
        return self.run("random", **settings)

    def montecarlo(self, **settings: Any) -> "Result":
        """Monte Carlo over load seeds and uncertain model values."""
        return self.run("montecarlo", **settings)

    def calibrate(self, **settings: Any) -> "Result":
        """The calibration study of the unprinted beam configuration."""
        return self.run("calibrate", **settings)


class Result:
    """A task's result: the CLI's ``--json`` document (:meth:`to_json`) and its values as Python
    objects (:attr:`data`; numeric arrays as numpy arrays: int64 where the document holds
    integers, else float64). ``result["key"]`` and ``result.key`` read :attr:`data`."""

    def __init__(self, kind: str, doc: str, written: Optional[List[str]] = None) -> None:
        self.kind = kind
        self._doc = doc
        #: The files written (``write=True``), in order.
        self.written: List[str] = written or []
        self._data: Optional[Dict[str, Any]] = None

    def to_json(self) -> str:
        """The CLI's ``--json`` document for the same input (without the final newline)."""
        return self._doc

    @property
    def data(self) -> Dict[str, Any]:
        """The document as Python objects, numeric arrays as numpy arrays."""
        if self._data is None:
            self._data = _core.to_python(self._doc)
        return self._data

    def columns(self, pointer: str) -> Dict[str, Any]:
        """The array of records at the JSON pointer ``pointer`` (``"/events"``) as columns:
        field -> numpy array of one entry per record (stacked into ``(n, ...)`` when every
        record holds an equal-shape array; nested records as nested columns)."""
        return _core.columns(self._doc, pointer)

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_"):
            raise AttributeError(key)
        try:
            return self.data[key]
        except KeyError:
            raise AttributeError(key) from None

    def keys(self) -> List[str]:
        """The document's top-level fields."""
        return list(self.data.keys())

    def __repr__(self) -> str:
        return f"<vibroimpact.{type(self).__name__} {self.kind}: {', '.join(self.keys())}>"


def _complex(a: np.ndarray) -> np.ndarray:
    """``(..., 2)`` float pairs (re, im) as complex128 of shape ``(...)``."""
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0:
        return np.zeros(a.shape[:-1] if a.ndim > 1 else (0,), dtype=np.complex128)
    return a[..., 0] + 1j * a[..., 1]


class ModesResult(Result):
    """``modes``: ``frequencies_rad_s`` (float64, (n,)), ``ratios`` to the fundamental,
    ``dimensionless`` (omega_i / omega0), ``continuous_rad_s`` (the continuous beam's)."""


class ExportResult(Result):
    """``export``: the assembled system of eq. 1, ``M x'' + C x' + K x = f cos(omega tau)``."""

    @property
    def M(self) -> np.ndarray:
        """Mass matrix, float64 (ndof, ndof)."""
        return self.data["mass"]

    @property
    def C(self) -> np.ndarray:
        """Damping matrix (Rayleigh, c_m M + c_k K), float64 (ndof, ndof)."""
        return self.data["damping"]

    @property
    def K(self) -> np.ndarray:
        """Stiffness matrix, float64 (ndof, ndof)."""
        return self.data["stiffness"]

    @property
    def f(self) -> np.ndarray:
        """Load amplitude vector, float64 (ndof,)."""
        return self.data["force"]


class SimulateResult(Result):
    """``simulate``: the contact events and the final state."""

    @property
    def events(self) -> Dict[str, Any]:
        """The event table as columns: ``tau`` (float64, (n,)), ``site`` (int64), ``kind``
        (list of str: ``enter`` / ``leave``), ``x``, ``v`` (float64; units of X0, dx/dtau)."""
        return self.columns("/events")

    @property
    def final_x(self) -> np.ndarray:
        """Final displacements, float64 (ndof,)."""
        return self.data["final"]["x"]

    @property
    def final_v(self) -> np.ndarray:
        """Final velocities, float64 (ndof,)."""
        return self.data["final"]["v"]


class OrbitResult(Result):
    """``orbit``: a periodic orbit (Newton on the Poincaré map) and its Floquet multipliers."""

    @property
    def x(self) -> np.ndarray:
        """The orbit's state on the section: displacements, float64 (ndof,)."""
        return self.data["state"]["x"]

    @property
    def v(self) -> np.ndarray:
        """The orbit's state on the section: velocities, float64 (ndof,)."""
        return self.data["state"]["v"]

    @property
    def multipliers(self) -> np.ndarray:
        """The Floquet multipliers (eigenvalues of the map's Jacobian), complex128 (2 ndof,)."""
        return _complex(self.data["multipliers"])


class ContinuationResult(Result):
    """``continue``: a branch (or a branch tree with ``switch``) of periodic orbits."""

    @property
    def points(self) -> Dict[str, Any]:
        """The branch's points as columns: ``param`` (float64, (n,)), ``stable``, ``symmetric``
        (bool), ``impacts``, ``iterations`` (int64), ``multipliers`` (float64 (n, 2 ndof, 2):
        see :attr:`multipliers`), ``section_velocities`` (float64 (n, k) when every point has k
        impacts, else a list), ``tests`` (the test functions, columns of float64)."""
        return self.columns("/points")

    @property
    def param(self) -> np.ndarray:
        """The continuation parameter of each point, float64 (n,)."""
        return self.points["param"]

    @property
    def stable(self) -> np.ndarray:
        """Whether each point is stable (all |multipliers| < 1), bool (n,)."""
        return self.points["stable"]

    @property
    def multipliers(self) -> np.ndarray:
        """Multipliers of each point, complex128 (n, 2 ndof)."""
        return _complex(self.points["multipliers"])

    @property
    def bifurcations(self) -> List[Dict[str, Any]]:
        """The located bifurcations as records (``kind``, ``param``, ``multipliers``, ...)."""
        b = self.data.get("bifurcations")
        return list(b) if isinstance(b, list) else []


class DiagramResult(Result):
    """``diagram``: the brute-force bifurcation diagram (Fig. 2)."""

    @property
    def points(self) -> Dict[str, Any]:
        """Per parameter value: ``param`` (float64, (n,)), ``index`` (int64), ``v`` and ``x``
        (the kept section values; an ndarray (n, keep) when all have ``keep``, else a list)."""
        return self.columns("/points")

    def scatter(self, field: str = "v") -> "tuple[np.ndarray, np.ndarray]":
        """The diagram as two flat float64 arrays (param repeated, value), for a scatter plot."""
        pts = self.data["points"]
        ps = [np.full(len(p[field]), p["param"], dtype=np.float64) for p in pts]
        vs = [np.asarray(p[field], dtype=np.float64) for p in pts]
        if not ps:
            return np.zeros(0), np.zeros(0)
        return np.concatenate(ps), np.concatenate(vs)


_RESULTS = {
    "modes": ModesResult,
    "export": ExportResult,
    "simulate": SimulateResult,
    "orbit": OrbitResult,
    "continue": ContinuationResult,
    "diagram": DiagramResult,
}


def run_scene(path: str, *, write: bool = False) -> Result:
    """Run a scene file: the document of ``vibroimpact run SCENE --json``."""
    return Model.from_scene(path).run_scene_task(write=write)


def _default_task(name: str, kind: str):
    def task(model: Optional[Model] = None, **settings: Any) -> Result:
        return (model or Model()).run(kind, **settings)

    task.__name__ = name
    task.__qualname__ = name
    task.__doc__ = (
        f"The ``{kind}`` task on ``model`` (default: the default beam); "
        f"see :meth:`Model.{name}`."
    )
    return task


for _name, _kind in TASKS.items():
    globals()[_name] = _default_task(_name, _kind)
    __all__.append(_name)
del _name, _kind
