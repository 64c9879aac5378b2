"""Type stubs of the native module clfcert._clfcert (re-exported by clfcert)."""

import os
from typing import Any, Iterator, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
#: A path, the bytes of a file, or a file-like object (``io.BytesIO``, an open file).
Source = Union[PathLike, bytes, bytearray, memoryview, Any]
#: A number or a (lo, hi) range.
Range = Union[float, Tuple[float, float]]
Verdict = Literal["certified", "refuted", "inconclusive"]
#: None or "model": the linear controller stored in the model file; False: none;
#: (k1, k2): u = k1 d_e + k2 theta_e.
Controller = Union[None, Literal["model"], Literal[False], Tuple[float, float]]

class ClfcertError(Exception):
    """The base of every clfcert exception."""

class InputError(ClfcertError):
    """An input that cannot be read."""

    file: str
    field: Optional[str]
    problem: str

class UsageError(ClfcertError):
    """Arguments that contradict each other or ask for the impossible."""

class InternalError(ClfcertError):
    """An internal error of clfcert (a bug)."""

class Model:
    """A CLF network V(d_e, theta_e) from R^2 to R."""

    @staticmethod
    def from_layers(
        layers: Sequence[Tuple[npt.ArrayLike, npt.ArrayLike, str]],
    ) -> "Model":
        """A model from [(W, b, activation), ...]: W of shape (outputs, inputs) (the layout
        of torch.nn.Linear.weight), b of shape (outputs,), activation one of "tanh",
        "relu", "leaky_relu:ALPHA", "sigmoid", "softplus", "identity"."""
    def layers(self) -> list[Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], str]]:
        """The layers as numpy arrays (the inverse of from_layers)."""
    def value(self, d: float, theta: float) -> float:
        """V(d, theta) in binary64 (not an enclosure)."""
    @property
    def architecture(self) -> str: ...
    @property
    def sha256(self) -> str:
        """SHA-256 of the bytes the model was read from (what certificates name)."""
    @property
    def format(self) -> Literal["onnx", "json", "toml"]: ...
    @property
    def controller(self) -> Optional[Tuple[float, float]]: ...
    def to_bytes(self) -> bytes: ...
    def save(self, path: PathLike) -> None:
        """Writes the model's bytes (atomically)."""

def load_model(source: Source) -> Model:
    """Reads an ONNX, JSON or TOML model from a path, bytes or a file-like object (e.g.
    the io.BytesIO that torch.onnx.export wrote into)."""

class Vehicle:
    """The parameters a certificate is proved for; every value of a range is covered."""

    def __init__(
        self,
        *,
        speed: Range,
        wheelbase: Range,
        max_steer: float,
        r_in: float,
        r_out: float,
        curvature: Optional[Range] = None,
        footprint: Optional[Tuple[float, float, float]] = None,
        disturbance: Optional[Tuple[float, float]] = None,
    ) -> None: ...
    @staticmethod
    def from_file(source: Source) -> "Vehicle":
        """Reads a vehicle file (TOML)."""
    def to_toml(self) -> str: ...
    speed: Tuple[float, float]
    wheelbase: Tuple[float, float]
    curvature: Tuple[float, float]
    max_steer: float
    r_in: float
    r_out: float
    footprint: Optional[Tuple[float, float, float]]
    disturbance: Optional[Tuple[float, float]]

class Condition:
    name: str
    verdict: Verdict
    margin: Optional[Tuple[float, float]]
    margin_meaning: str
    witness: Optional[Tuple[float, float]]
    counterexample: Optional[npt.NDArray[np.float64]]
    counterexample_value: Optional[Tuple[float, float]]
    counterexample_at: Optional[str]
    boxes: int
    seconds: float
    stopped: Optional[str]
    z3_closed: int
    z3_queries: int

class CertifyResult:
    verdict: Verdict
    claim: str
    certified: bool
    conditions: list[Condition]
    seconds: float
    boxes: int
    certificate: str
    counterexamples: npt.NDArray[np.float64]
    """Every counterexample state, shape (n, 2)."""
    report: dict[str, Any]
    def write_certificate(self, path: PathLike) -> None: ...
    def __bool__(self) -> bool: ...

def certify(
    model: Model,
    vehicle: Vehicle,
    *,
    conditions: Optional[Sequence[str]] = None,
    claim: Optional[Literal["invariance", "closed_loop"]] = None,
    controller: Controller = None,
    timeout: Optional[float] = None,
    threads: Optional[int] = None,
    max_boxes: int = 20_000_000,
    min_width: float = 1e-6,
    z3: bool = True,
    z3_timeout_ms: int = 5000,
) -> CertifyResult:
    """Proves a claim (default: closed_loop with a controller, else invariance) or exactly
    the given conditions ("decrease", "positivity", "roa", "controller_bound",
    "controller_decrease"). The GIL is released; Ctrl-C raises KeyboardInterrupt."""

class AuditResult:
    valid: bool
    claim_holds: bool
    claim: str
    verdict: Verdict
    problems: list[str]
    smt_unchecked: int
    out_of_time: bool
    leaves_checked: int
    seconds: float
    report: dict[str, Any]
    def __bool__(self) -> bool: ...

def audit(
    certificate: Union[CertifyResult, "MissionResult", "AnalyzeResult", str, bytes, PathLike],
    model: Model,
    vehicle: Vehicle,
    *,
    path: Optional[PathLike] = None,
    controller: Controller = None,
    with_z3: bool = False,
    z3_timeout_ms: int = 20_000,
    timeout: Optional[float] = None,
) -> AuditResult:
    """Re-checks a certificate with the independent checker. A str starting with '{' is the
    certificate's JSON, another str a path. With `timeout` (seconds), the leaves left when it
    runs out are not re-checked: the result is then not valid, with `out_of_time` set."""

class Enclosure:
    lo: float
    hi: float
    certified: Literal["lower", "upper"]
    bound: float
    def __iter__(self) -> Iterator[float]: ...

class AnalyzeResult:
    figures: dict[str, Enclosure]
    certificate: str
    analysis: dict[str, Any]
    def write_certificate(self, path: PathLike) -> None: ...

def analyze(
    model: Model,
    vehicle: Vehicle,
    *,
    start: Optional[Tuple[float, float]] = None,
    dt: float = 150e-6,
    tol: float = 1e-3,
    direct: bool = True,
    level: Optional[float] = None,
    disturbance: bool = True,
    disturbance_direction: Optional[Tuple[float, float]] = None,
    controller: Controller = None,
    timeout: Optional[float] = None,
    threads: Optional[int] = None,
) -> AnalyzeResult:
    """The certified figures (u_req, curvature limits, beta*, beta_in, the ROA, ...);
    with ``level`` C also the extents of S_C and the direct curvature limit on it (what a
    mission with funnel level c_m = C uses); with ``disturbance`` the largest certified
    disturbance along ``disturbance_direction`` (a0 m/s, b0 rad/s; default the car's own
    lateral speed and yaw-rate authority): figures ``disturbance.{A,roa}.{d,theta}``."""

class MissionResult:
    verdict: Literal["certified", "rejected", "inconclusive"]
    certified: bool
    reasons: list[str]
    c_m: Optional[float]
    deviation: Optional[Tuple[float, float]]
    certificate: Optional[str]
    report: dict[str, Any]
    def write_certificate(self, path: PathLike) -> None: ...
    def __bool__(self) -> bool: ...

def mission(
    path: PathLike,
    model: Model,
    vehicle: Vehicle,
    *,
    start: Optional[Tuple[float, float, float]] = None,
    dt: Optional[float] = None,
    monitor_config: Union[None, bool, Source] = None,
    tol: float = 1e-3,
    threads: Optional[int] = None,
) -> MissionResult:
    """Certifies a path file and a start pose (x, y, heading); monitor_config: the runtime
    monitor's configuration (None: its default; False: no monitor)."""

class Decision:
    verdict: Literal["accept", "veto", "emergency"]
    reason: str
    steer: float
    proof: Literal["none", "level", "decrease"]
    command: int

class Monitor:
    """The runtime monitor of a certificate (built after a full audit)."""

    def __init__(
        self,
        certificate: Union[MissionResult, CertifyResult, str, bytes, PathLike],
        model: Model,
        vehicle: Vehicle,
        path: Optional[PathLike] = None,
        *,
        config: Optional[Source] = None,
    ) -> None: ...
    def check(
        self,
        d: float,
        theta: float,
        speed: float,
        kappa: float,
        t: float,
        u: float,
        *,
        err_d: float = 0.0,
        err_theta: float = 0.0,
        err_speed: float = 0.0,
        steer: Optional[float] = None,
        err_steer: float = 0.0,
        applied: int = 0,
    ) -> Decision: ...
    def reset(self) -> None: ...
    def new_session(self, id: int) -> None: ...
    level: float
    summary: dict[str, Any]
