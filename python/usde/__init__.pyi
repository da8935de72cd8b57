"""Type stubs of usde (the extension module usde._usde)."""

from os import PathLike
from typing import Any, Literal, Mapping, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

# The estimator kinds, as usde_core::compose::Kind lists them (crates/python/tests/stubs.rs
# checks this line; USDE_BLESS=1 rewrites it).
Kind = Literal["pd", "ndo", "usde", "mude", "gmo"]
KINDS: tuple[Kind, ...]

class Error(ValueError):
    """A value usde refused: an argument, a URDF, a scenario. Its message names the value."""

class UrdfError(Error):
    """A URDF that is not a usable arm."""

class ScenarioError(Error):
    """A scenario that cannot be loaded, or a run that diverged."""

class LogError(Error):
    """A recorded log that cannot be read or estimated: its message names the line or column."""

def estimate(
    arm: Arm,
    path: str | PathLike[str] | Mapping[str, ArrayLike],
    kind: Kind,
    k: float = 0.02,
    sigma: float = 50.0,
    velocity_filter: float | None = None,
    columns: str | dict[str, Any] | None = None,
    layout: str | PathLike[str] | None = None,
) -> dict[str, Any]:
    """The estimate of a recorded log, text or a ROS 2 bag (MCAP JointState), or a log of arrays
    {"t" (rows), "q", "tau" and optionally "dq" (rows x joints)}, as `usde estimate`
    computes it: {"t", "estimate"
    (rows x joints), "residual" (the external torque: d_hat, or the USDE's eps_hat + H_f; rows x
    joints), "quantity" ("eps_hat" or "d_hat"), "status", "status_message"}. A robot's
    own layout with `columns` ("t=stamp, t_unit=ns, q=pos_*, dq=vel_*, tau=cur_*,
    tau_scale=0.12", or a dict with those keys) or `layout` (a TOML file with them). Repeated or
    backward timestamps, gaps and rows too far apart for the estimator are warned about
    (UserWarning, the words `usde estimate` prints). A bad log or layout raises LogError naming
    the line, column or key."""

def detect(
    arm: Arm,
    path: str | PathLike[str] | Mapping[str, ArrayLike],
    kind: Kind = "gmo",
    threshold: float | ArrayLike | None = None,
    calibrate: str | PathLike[str] | Mapping[str, ArrayLike] | list[str | PathLike[str] | Mapping[str, ArrayLike]] | None = None,
    band: Mapping[str, ArrayLike] | None = None,
    scheduled: bool = False,
    margin: float = 1.5,
    min_duration: float = 0.003,
    release: float = 0.8,
    settle: float = 1.0,
    k: float = 0.02,
    sigma: float = 50.0,
    velocity_filter: float | None = None,
    columns: str | dict[str, Any] | None = None,
    layout: str | PathLike[str] | None = None,
) -> dict[str, Any]:
    """Collisions along the log at `path` (a file, or a log of arrays as `estimate` takes), as
    `usde detect` finds them: the residual of `kind` ("gmo", "mude" or "ndo": d_hat; "usde": its
    external torque eps_hat + H_f, eq. 4, with the model's H filtered as eps is) against a band per joint, static (`threshold`: one value or one per
    joint [N m]) or calibrated on the contact-free log `calibrate` (or a list of logs:
    experiments calibrated as one band that covers them all; `margin` times its largest
    residual, or with `scheduled` a band on |qd| and |tau|), or a band already calibrated
    (`band`: the "band" an earlier call returns, to score many logs against one calibration); a
    contact after `min_duration` [s] above the band, ended after as long below `release` of it;
    the first `settle` seconds of each log left out. Returns {"contacts": [{"onset", "detected", "end", "link" (0-based: the contact
    is on its link or beyond), "joints" (bools), "peak", "external", "external_at"}], "band": {"base",
    "velocity", "torque"}, "t", "residual" (rows x joints), "bands" (rows x joints),
    "in_contact"}."""

def identify(
    urdf: str | PathLike[str],
    logs: Sequence[str | PathLike[str] | list[str | PathLike[str]]],
    validate: Sequence[str | PathLike[str] | list[str | PathLike[str]]] | None = None,
    columns: str | dict[str, Any] | None = None,
    layout: str | PathLike[str] | None = None,
    k: float = 0.2,
    armature: bool = True,
    friction: bool = True,
    coulomb_velocity: float = 0.01,
    tip: str | None = None,
    root: str | None = None,
    lock: dict[str, float] | None = None,
    gravity: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """The arm of `urdf` identified from its `logs` (each a path, or a list of one loop's files
    joined on time), read as `estimate` reads them, without acceleration: every body's mass,
    centre of mass and inertia, and each joint's rotor inertia and viscous and Coulomb friction.
    Returns what `usde identify` writes to identify.json ("parameters", "base", "masses",
    "validation" on the `validate` logs, "rank", "condition", ...) and "urdf": the identified
    URDF's text. A bad log raises LogError; an arm the logs cannot identify, Error."""

ArrayLike = npt.NDArray[np.float64] | Sequence[float]

class Arm:
    """A robot arm: the paper's SCARA or a serial arm from a URDF."""

    @staticmethod
    def scara() -> Arm:
        """The paper's SCARA (eq. 26, Table I; Christoffel Coriolis matrix; no gravity)."""
    @staticmethod
    def from_urdf(
        path: str | PathLike[str],
        tip: str | None = None,
        root: str | None = None,
        lock: Mapping[str, float] | None = None,
        gravity: ArrayLike | None = None,
        strict: bool = False,
        friction: str | bool | None = None,
    ) -> Arm:
        """An arm from a URDF file, gravity [m/s^2] in the frame of the file's root link: the
        path from link `root` (default: the file's root) to link `tip` (needed when the file is
        a tree with several ends); every other joint is held at 0 or at `lock[joint]` (mimic
        joints follow their master) and its links are carried. `gravity`: 3 finite numbers
        (None: 0, 0, -9.81). Implausible inertias are UserWarnings, UrdfErrors when `strict`.
        FileNotFoundError, IsADirectoryError or PermissionError if the file cannot be opened,
        UrdfError if it is not a valid arm. `friction`: whether each joint's <dynamics damping
        friction> is known friction of the model (`friction(qd)`, subtracted by the MUDE, GMO,
        NDO and controller (23)): "auto" (None, the default) only from a file `usde identify`
        wrote (a published URDF's damping is a simulator hint; a UserWarning says what was left
        out), "use" (True) from any file, "ignore" (False) never."""
    @property
    def chain(self) -> dict[str, Any] | None:
        """For a URDF arm, `{"root": link, "tip": link, "held": {joint: value}}`; None for the
        SCARA."""
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def joint_names(self) -> list[str]:
        """The joints' names, root to tip."""
    def mass_matrix(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """The inertia matrix M(q), dof x dof."""
    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> npt.NDArray[np.float64]:
        """The Christoffel Coriolis matrix C(q, qd) (M' - 2C skew-symmetric)."""
    def mass_matrix_dot(self, q: ArrayLike, qd: ArrayLike) -> npt.NDArray[np.float64]:
        """The time derivative M'(q, qd) of the inertia matrix."""
    def gravity(self, q: ArrayLike) -> npt.NDArray[np.float64]:
        """The gravity torque G(q)."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> npt.NDArray[np.float64]:
        """Inverse dynamics M(q) qdd + C(q, qd) qd + G(q) (rigid bodies and rotor inertia; add
        `friction(qd)` for the model's whole torque)."""
    def friction(self, qd: ArrayLike) -> npt.NDArray[np.float64]:
        """The model's known joint friction f(qd) = damping qd + friction tanh(qd / v_c) from the
        URDF's <dynamics> (zeros without it), the torque it takes from the drive: the MUDE, GMO,
        NDO and controller (23) subtract it; `rnea` does not include it."""
    def jacobian(
        self, q: ArrayLike, link: str | None = None, offset: ArrayLike | None = None
    ) -> npt.NDArray[np.float64]:
        """The geometric Jacobian of a point at q: the origin of `link` (default: the tip) moved
        by `offset` [m] in that link's frame. 6 x dof, rows the point's linear velocity then the
        link's angular velocity in the root frame (a force f and moment m there make J^T [f, m])."""
    def wrench(
        self,
        q: ArrayLike,
        tau_ext: ArrayLike,
        link: str | None = None,
        offset: ArrayLike | None = None,
        frame: Literal["world", "link"] = "world",
        tare: ArrayLike | None = None,
        damping: ArrayLike | None = None,
    ) -> dict[str, Any]:
        """The wrench at a point whose joint torque is `tau_ext`, by a damped least squares on
        the Jacobian's singular directions: {"force", "torque", "singular_values",
        "directions", "damped"}."""

class Controller:
    """One estimator + controller loop with the hardware semantics of the core's SampledLoop:
    bad samples (NaN, infinite, out of bounds, a bad dt) leave the estimator untouched and the
    torque follows `on_reject`; the estimator is fed the applied torque; dt is measured."""

    def __init__(
        self,
        arm: Arm,
        kind: Kind,
        k: float = 0.02,
        K: ArrayLike | None = None,
        eta: ArrayLike | None = None,
        period: float = 1e-3,
        sigma: float = 50.0,
        torque_limits: ArrayLike | None = None,
        q_bounds: ArrayLike | None = None,
        qd_bounds: ArrayLike | None = None,
        on_reject: str = "hold",
        velocity_filter: float | None = None,
        ndo_scheme: str = "exponential",
        error_limits: ArrayLike | None = None,
        velocity_limits: ArrayLike | None = None,
        on_runaway: str = "damp",
        friction_check: str = "clamp",
    ) -> None:
        """`kind`: "usde" (with controller 15), "mude", "ndo", "gmo" (with controller 23) or
        "pd". `k` [s]: filter constant (the GMO's K_O = I/k). `K`, `eta`: diagonal gains
        (default K: a 40 rad/s bandwidth times each M_ii at the zero pose, the same meaning on
        every arm; a K the period cannot hold is refused, naming the joint and the largest safe
        value; default eta: 1 per joint). `period` [s]: the nominal period. `sigma` [1/s]: the
        NDO's. `torque_limits`, `q_bounds`, `qd_bounds`: per joint, None for none. `on_reject`:
        "hold" or "zero". `velocity_filter` [s]: differentiate positions (None: measured
        velocity). `error_limits`, `velocity_limits`: runaway limits on |q - q_d| and |qd| (inf:
        none; default pi/2 rad or 0.5 m, and twice the URDF's <limit velocity> or 10 rad/s, 2
        m/s): past one, `status_code` is "runaway" and the loop stops pushing: that tick and
        every later one until reset() return the `on_runaway` torque, "damp" (tau = -D qd,
        D = min(K, 10 M_ii(0)): no positive work, zero on a blocked arm) or "zero".
        `friction_check`: a model friction whose viscous slope is beyond the joint's K is
        "clamp"ed to K with a UserWarning naming the joint (`warnings`), or "refuse"d.
        usde.Error names the refused parameter."""
    @property
    def K(self) -> npt.NDArray[np.float64]:
        """The feedback gains per joint, as given or derived."""
    @property
    def k(self) -> float:
        """The filter constant [s]."""
    @property
    def eta(self) -> npt.NDArray[np.float64]:
        """eta per joint [1/s]."""
    @property
    def warnings(self) -> list[str]:
        """What the controller changed when it was built (a friction clamped), one line each."""
    def step(
        self,
        q: ArrayLike,
        qd: ArrayLike | None,
        q_d: ArrayLike,
        qd_d: ArrayLike | None = None,
        qdd_d: ArrayLike | None = None,
        dt: float | None = None,
        tau_applied: ArrayLike | None = None,
    ) -> npt.NDArray[np.float64]:
        """One tick: measured q, qd (may be None with velocity_filter), the reference, the time
        dt [s] since the last tick (None: the nominal period), the torque the drive applied over
        the last period (None: the controller's own clamped command). Returns the torque."""
    @property
    def estimate(self) -> npt.NDArray[np.float64]:
        """The last good estimate: eps_hat (USDE) or d_hat (the others); zero for PD."""
    @property
    def residual(self) -> npt.NDArray[np.float64]:
        """The last good external-torque residual, what Detector.step takes: d_hat (MUDE,
        GMO, NDO), eps_hat + H_f (USDE: its estimate plus the model's H through its own
        filter); zero for PD."""
    @property
    def status(self) -> str:
        """"ok", or why the last sample was rejected, the joint named ("q of joint `elbow` is
        not finite")."""
    @property
    def status_code(self) -> str:
        """"ok", "not-finite", "out-of-bounds", "runaway", "bad-period" or
        "non-finite-output"."""
    @property
    def status_signal(self) -> str | None:
        """"q", "qd" or "tau_applied" when the status is about one."""
    @property
    def status_joint(self) -> int | None:
        """The 0-based index of the joint the status is about, if any."""
    @property
    def dof(self) -> int: ...
    @property
    def kind(self) -> Kind: ...
    def reset(self) -> None:
        """Back to the state before the first tick."""
    def wrench_at(
        self,
        link: str | None = None,
        offset: ArrayLike | None = None,
        frame: Literal["world", "link"] = "world",
        damping: ArrayLike | None = None,
    ) -> None:
        """From the next tick on, the wrench at `offset` [m] of `link` (default: the tip's
        origin), from each good tick's q and residual, as Arm.wrench gives it."""
    @property
    def wrench(self) -> dict[str, Any] | None:
        """The last wrench (wrench_at) less its tare: {"force", "torque", "singular_values",
        "directions", "damped"}; None before wrench_at or its first good tick."""
    def tare_wrench(self) -> npt.NDArray[np.float64]:
        """Zeroes the wrench at the last tick; returns the tare (force then torque)."""

class Guide:
    """Hand guiding: the tool follows M_a v' + D_a v = band(F) under the wrench at it (world
    axes), translation then rotation in each pair; the joints follow by a damped least squares
    at the reference pose. step returns the joint reference a Controller tracks."""

    def __init__(
        self,
        arm: Arm,
        q: ArrayLike,
        link: str | None = None,
        offset: ArrayLike | None = None,
        mass: ArrayLike | None = None,
        damping: ArrayLike | None = None,
        dead_band: ArrayLike | None = None,
        max_speed: ArrayLike | None = None,
        ik_damping: ArrayLike | None = None,
    ) -> None: ...
    def step(
        self, wrench: ArrayLike | dict[str, Any], dt: float = 1e-3
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """One sample under `wrench` (force then moment, world; or Controller.wrench's dict)
        held over dt [s]: (q_d, qd_d, qdd_d)."""
    def reference(
        self,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The joint reference after the last step."""
    def hold(self, q: ArrayLike) -> None:
        """Holds the pose q with the tool at rest."""
    @property
    def twist(self) -> npt.NDArray[np.float64]:
        """The commanded tool twist (linear then angular, world)."""

class Detector:
    """The collision detector `usde detect` runs, one tick at a time on a residual (the
    `residual` of a Controller of any kind): the band base + velocity |qd| +
    torque |tau| per joint, a contact confirmed after `min_duration` [s] above it and ended
    after as long below `release` times it. `usde.detect(...)["band"]` is a calibrated band to
    build it from."""

    def __init__(
        self,
        base: ArrayLike,
        velocity: ArrayLike | None = None,
        torque: ArrayLike | None = None,
        min_duration: float = 0.003,
        release: float = 0.8,
    ) -> None: ...
    def step(
        self, t: float, r: ArrayLike, qd: ArrayLike | None = None, tau: ArrayLike | None = None
    ) -> dict[str, Any]:
        """One tick: {"in_contact", "started", "ended"}, "ended" the contact that ended at
        this tick ({"onset", "detected", "end", "link", "joints", "peak", "external",
        "external_at"}) or None."""
    def finish(self) -> dict[str, Any] | None:
        """The contact under way, ended at the last tick, or None."""
    def reset(self) -> None:
        """Back to no contact (the parameters stay)."""
    @property
    def dof(self) -> int: ...

class RunResult:
    """One controller's run of a scenario."""

    @property
    def metrics(self) -> dict[str, list[float] | None]:
        """As in metrics.json: rmse_e, max_abs_e_late, rms_est_err and rms_truth (None for PD)."""
    @property
    def columns(self) -> dict[str, npt.NDArray[np.float64]]:
        """The trace, named as the CLI's CSV columns."""
    @property
    def controller(self) -> str: ...
    @property
    def status(self) -> str:
        """"ok", "runaway" (went to the end but lost the reference) or "diverged" (stopped: the
        columns end there and the metrics are None), as in metrics.json."""
    @property
    def status_message(self) -> str:
        """What happened, in words ("ok" if nothing did)."""
    @property
    def status_t(self) -> float | None:
        """When it went wrong [s], None if it did not."""
    @property
    def status_joint(self) -> int | None:
        """The joint (0-based) that went wrong, None if none did."""
    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame with the CLI's CSV columns."""

def simulate(
    scenario: str | PathLike[str] | Mapping[str, Any],
    max_steps: float = 2e8,
    max_samples: float = 2e7,
) -> dict[str, RunResult]:
    """Runs a scenario (a TOML file's path, TOML text, or a dict of its fields) with each of its
    controllers (a string with a newline or `=` is TOML text; pass such a path as a Path). A run
    that diverges or runs away is kept and marked by its `status`. A run costing more than
    `max_steps` plant steps or `max_samples` recorded
    samples per controller is refused before it starts. ValueError carries the CLI's one-line
    message; OSError if a file is unreadable (or larger than 16 MiB)."""

def sweep(
    scenario: str | PathLike[str] | Mapping[str, Any],
    grid: Mapping[str, Sequence[float]],
    seeds: int | None = None,
    backend: str = "local",
    chunks: int | None = None,
    max_steps: float = 2e8,
    max_samples: float = 2e7,
) -> Any:
    """Runs `scenario` at every point of the product of `grid` ({TOML path: values}), each with
    sensor seeds 0..seeds-1 if given; returns a pandas DataFrame with the columns of `usde
    sweep`'s sweep.csv. `backend`: "local" (all cores here) or "ray" (chunks of the grid as Ray
    tasks on the cluster `ray.init` connected to; the same table)."""

