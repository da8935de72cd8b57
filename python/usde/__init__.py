"""usde: the unknown system dynamics estimators of Na et al. (USDE, MUDE), the NDO, the GMO and
their composite controllers, for robot arms, from Python.

    import usde
    arm = usde.Arm.scara()                       # or usde.Arm.from_urdf("arm.urdf")
    ctl = usde.Controller(arm, "usde", k=0.02, period=1e-3, torque_limits=[12.0, 12.0])
    tau = ctl.step(q, qd, q_d, qd_d, qdd_d, dt=1e-3)   # one real-time tick, numpy in and out
    ctl.status                                   # "ok", or why the sample was rejected
    res = usde.simulate("scenarios/paper-sim.toml")
    res["usde"].metrics, res["usde"].to_pandas()
    table = usde.sweep("scenarios/paper-exp-sine.toml", {"gains.k": [0.01, 0.02, 0.05]}, seeds=3)

Everything runs in the Rust core: this package converts arguments and adds no logic. Errors:
usde.Error (a ValueError) names a refused value, with usde.UrdfError, usde.ScenarioError and
usde.LogError below it; a file that cannot be opened raises FileNotFoundError, IsADirectoryError or
PermissionError. usde.KINDS lists the estimator kinds ("pd", "ndo", "usde", "mude", "gmo").
"""

from ._usde import (
    KINDS,
    Arm,
    Controller,
    Detector,
    Error,
    Guide,
    LogError,
    RunResult,
    ScenarioError,
    UrdfError,
    detect,
    estimate,
    identify,
    simulate,
    __version__,
)
from .sweep import sweep

__all__ = [
    "KINDS",
    "Arm",
    "Controller",
    "Detector",
    "Error",
    "Guide",
    "LogError",
    "RunResult",
    "ScenarioError",
    "UrdfError",
    "detect",
    "estimate",
    "identify",
    "simulate",
    "sweep",
    "__version__",
]


def __getattr__(name: str):
    # `usde.mujoco` after a bare `import usde` (the module imports MuJoCo, so only when asked).
    if name == "mujoco":
        import importlib

        return importlib.import_module(".mujoco", __name__)
    raise AttributeError(f"module 'usde' has no attribute {name!r}")
