"""Type stubs of vibroimpact (the Python layer over the extension vibroimpact._core).

Units throughout: displacements in units of the gap X0 (``contact.gap_m``), time tau = omega0 t,
velocities dx/dtau, the forcing frequency omega = Omega / omega0 (dimensionless); fields named
``*_rad_s`` in rad/s. Settings keyword arguments are the fields of the scene's ``task`` object
(docs/scenes.md); a field spelled as a Python keyword (``from``) is passed as ``**{"from": x}``.
"""

from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str
TASKS: Dict[str, str]

class BadInput(ValueError):
    """Bad input (the CLI's exit code 2), with the CLI's message naming the key and range."""

class NumericalFailure(RuntimeError):
    """A numerical failure of a valid input (the CLI's exit code 3), with the CLI's message."""

def valid_keys() -> List[str]:
    """Every model key (the CLI's ``--set`` keys), sorted."""

def set_table_memory(mib: Optional[int] = None) -> None:
    """Bound every later integrator's contact-state tables to ``mib`` MiB (16..=16384); ``None``:
    each task's share of 2 GiB, the default."""

class Result:
    """A task's result: ``to_json()`` is the CLI's ``--json`` document; ``data`` its values with
    numeric arrays as numpy arrays (int64 where the document holds integers, else float64)."""

    kind: str
    written: List[str]
    def to_json(self) -> str: ...
    @property
    def data(self) -> Dict[str, Any]: ...
    def columns(self, pointer: str) -> Dict[str, Any]: ...
    def keys(self) -> List[str]: ...
    def __getitem__(self, key: str) -> Any: ...
    def __getattr__(self, key: str) -> Any: ...

class ModesResult(Result):
    """Eigenfrequencies of the free beam (Section 3.1): ``frequencies_rad_s`` float64 (n,)."""

class ExportResult(Result):
    """The system of eq. 1: M x'' + C x' + K x = f cos(omega tau)."""

    @property
    def M(self) -> npt.NDArray[np.float64]:
        """Mass matrix (ndof, ndof)."""
    @property
    def C(self) -> npt.NDArray[np.float64]:
        """Rayleigh damping matrix c_m M + c_k K (ndof, ndof)."""
    @property
    def K(self) -> npt.NDArray[np.float64]:
        """Stiffness matrix (ndof, ndof)."""
    @property
    def f(self) -> npt.NDArray[np.float64]:
        """Load amplitudes (ndof,)."""

class SimulateResult(Result):
    @property
    def events(self) -> Dict[str, Any]:
        """Contact events as columns: tau float64 (n,), site int64 (n,), kind list[str]
        (``enter``/``leave``), x float64 (n,) in units of X0, v float64 (n,) in dx/dtau."""
    @property
    def final_x(self) -> npt.NDArray[np.float64]:
        """Final displacements (ndof,)."""
    @property
    def final_v(self) -> npt.NDArray[np.float64]:
        """Final velocities (ndof,)."""

class OrbitResult(Result):
    @property
    def x(self) -> npt.NDArray[np.float64]:
        """Displacements of the orbit's point on the section (ndof,)."""
    @property
    def v(self) -> npt.NDArray[np.float64]:
        """Velocities of the orbit's point on the section (ndof,)."""
    @property
    def multipliers(self) -> npt.NDArray[np.complex128]:
        """Floquet multipliers, eigenvalues of the Poincaré map's Jacobian (2 ndof,)."""

class ContinuationResult(Result):
    @property
    def points(self) -> Dict[str, Any]:
        """Points as columns: param float64 (n,), stable/symmetric bool (n,), impacts int64 (n,),
        multipliers float64 (n, 2 ndof, 2), section_velocities float64 (n, k) or list, tests."""
    @property
    def param(self) -> npt.NDArray[np.float64]: ...
    @property
    def stable(self) -> npt.NDArray[np.bool_]: ...
    @property
    def multipliers(self) -> npt.NDArray[np.complex128]:
        """(n, 2 ndof)."""
    @property
    def bifurcations(self) -> List[Dict[str, Any]]: ...

class DiagramResult(Result):
    @property
    def points(self) -> Dict[str, Any]:
        """param float64 (n,), index int64 (n,), v and x: the kept section values per omega."""
    def scatter(self, field: str = "v") -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(param repeated, value) as flat float64 arrays for a scatter plot."""

class Model:
    """The default beam of Table 1 (``"beam"``) or the s.d.o.f. of eq. A.1 (``"sdof"``), changed
    by scene keys (``{"contact.gap1": 1.2, "contacts.1.node": 2}``), validated as ``--set``."""

    scene_task: Optional[Dict[str, Any]]
    description: str
    def __init__(self, kind: str = "beam", keys: Optional[Mapping[str, Any]] = None) -> None: ...
    @classmethod
    def from_scene(cls, path: str) -> "Model": ...
    def with_keys(self, keys: Mapping[str, Any]) -> "Model": ...
    @property
    def kind(self) -> str: ...
    def to_json(self) -> str: ...
    def run(self, kind: str, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result:
        """Run the task ``kind``; ``progress(done, total)``, if given, is called at most ten times a
        second from this thread (units of the task's progress line); Ctrl-C cancels the task."""
    def run_scene_task(self, *, write: bool = False) -> Result: ...
    def modes(self) -> ModesResult: ...
    def export(self) -> ExportResult: ...
    def simulate(self, *, omega: float, periods: int, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> SimulateResult:
        """Integrate eq. 1 with the contact forces of eq. 2 for ``periods`` forcing periods."""
    def orbit(self, *, omega: float, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> OrbitResult:
        """A periodic orbit by Newton on the Poincaré map (section ``impact`` or ``time``)."""
    def lyapunov(self, *, omega: float, **settings: Any) -> Result: ...
    def continuation(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> ContinuationResult:
        """Task ``continue``: param, from, to (pass as ``**{"from": a, "to": b}``), step, ..."""
    def curve(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def diagram(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> DiagramResult: ...
    def map(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def trajectory(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def psd(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def wear(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result:
        """Gap evolution by the wear law of eq. 6 along a stable orbit."""
    def manifold(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def basin(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def random(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def montecarlo(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...
    def calibrate(self, *, write: bool = False, progress: Optional[Callable[[int, int], Any]] = None, **settings: Any) -> Result: ...

def run_scene(path: str, *, write: bool = False) -> Result:
    """The document of ``vibroimpact run SCENE --json``."""

# The tasks on a model (default: the default beam).
def modes(model: Optional[Model] = None, **settings: Any) -> ModesResult: ...
def export(model: Optional[Model] = None) -> ExportResult: ...
def simulate(model: Optional[Model] = None, **settings: Any) -> SimulateResult: ...
def orbit(model: Optional[Model] = None, **settings: Any) -> OrbitResult: ...
def lyapunov(model: Optional[Model] = None, **settings: Any) -> Result: ...
def continuation(model: Optional[Model] = None, **settings: Any) -> ContinuationResult: ...
def curve(model: Optional[Model] = None, **settings: Any) -> Result: ...
def diagram(model: Optional[Model] = None, **settings: Any) -> DiagramResult: ...
def map(model: Optional[Model] = None, **settings: Any) -> Result: ...
def trajectory(model: Optional[Model] = None, **settings: Any) -> Result: ...
def psd(model: Optional[Model] = None, **settings: Any) -> Result: ...
def wear(model: Optional[Model] = None, **settings: Any) -> Result: ...
def manifold(model: Optional[Model] = None, **settings: Any) -> Result: ...
def basin(model: Optional[Model] = None, **settings: Any) -> Result: ...
def random(model: Optional[Model] = None, **settings: Any) -> Result: ...
def montecarlo(model: Optional[Model] = None, **settings: Any) -> Result: ...
def calibrate(model: Optional[Model] = None, **settings: Any) -> Result: ...
