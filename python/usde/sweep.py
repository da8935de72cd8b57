"""`usde.sweep`: a scenario over a grid of its numeric fields, times noise seeds, as a pandas
DataFrame with the columns of `usde sweep`'s sweep.csv (one row per run, controller and joint).

Every run is the Rust simulator's (`usde._usde._sweep`). The backends only decide where the grid
points run:

* ``backend="local"`` (the default): all cores of this machine;
* ``backend="ray"``: chunks of the grid as Ray tasks on the cluster ``ray.init`` connected to
  (``ray.init(address="auto")`` on a cluster node, ``ray.init("ray://head:10001")`` from
  outside, or a local one). Each task runs its chunk on its worker's cores. The table is the
  same as the local one, row for row. The scenario travels as TOML text; a URDF it names is read
  by the workers, so it must be at the same path on every node.
"""

from __future__ import annotations

import math
import os
from typing import Any, Mapping, Sequence

from . import _usde
from ._extras import require


def _portable(scenario: Any) -> Any:
    """The scenario as a task takes it: a file as its absolute path (so that the URDF paths in it
    resolve as here), text and dicts as they are."""
    if isinstance(scenario, os.PathLike) or (
        isinstance(scenario, str) and "\n" not in scenario and "=" not in scenario
    ):
        import pathlib

        return pathlib.Path(os.path.abspath(os.fspath(scenario)))
    return scenario


def sweep(
    scenario: Any,
    grid: Mapping[str, Sequence[float]],
    seeds: int | None = None,
    backend: str = "local",
    chunks: int | None = None,
    max_steps: float = 2e8,
    max_samples: float = 2e7,
):
    """Runs `scenario` (a path, TOML text or a dict, as `usde.simulate` takes it) at every point
    of the cartesian product of `grid` ({TOML path: values}, e.g. {"gains.k": [0.01, 0.02]}),
    each with sensor seeds 0..seeds-1 if `seeds` is given; returns a pandas DataFrame with the
    columns point, seed, one per swept field, controller, joint, status ("ok"; "runaway": some
    joint's tracking error passed the loop's runaway limit; "diverged": the simulation stopped,
    its metrics NaN), rmse_e, max_abs_e_late, rms_est_err, rms_truth. `backend` is "local" or "ray" (see the module's doc); `chunks` is
    how many Ray tasks the grid is split into (default: twice the cluster's CPUs)."""
    pd = require("pandas", "usde.sweep")

    axes = [(str(path), [float(v) for v in values]) for path, values in grid.items()]
    if backend == "local":
        columns = _usde._sweep(scenario, axes, seeds, None, max_steps, max_samples)
        return _frame(pd, columns, axes)
    if backend != "ray":
        raise ValueError(f"`backend`: expected \"local\" or \"ray\", got {backend!r}")
    ray = require("ray", 'usde.sweep(backend="ray")')

    if not ray.is_initialized():
        raise RuntimeError("backend=\"ray\": call ray.init(...) first (address=\"auto\" on a cluster)")
    # Validate the whole grid here first: a bad field is this call's ValueError, not a task's.
    _usde._sweep(scenario, axes, seeds, [], max_steps, max_samples)
    payload = _portable(scenario)
    total = math.prod(len(v) for _, v in axes) * (seeds or 1)
    if chunks is None:
        chunks = max(1, 2 * int(ray.cluster_resources().get("CPU", 1)))
    chunks = max(1, min(chunks, total))
    size = math.ceil(total / chunks)
    parts = [list(range(i, min(i + size, total))) for i in range(0, total, size)]
    task = ray.remote(_chunk)
    refs = [task.remote(payload, axes, seeds, p, max_steps, max_samples) for p in parts]
    frames = [_frame(pd, c, axes) for c in ray.get(refs)]
    return pd.concat(frames, ignore_index=True)


def _chunk(scenario, axes, seeds, points, max_steps, max_samples):
    """One Ray task: the rows of the grid points `points`, run on the worker's cores."""
    from usde import _usde as native

    return native._sweep(scenario, axes, seeds, points, max_steps, max_samples)


def _frame(pd, columns, axes):
    order = ["point", "seed", *[p for p, _ in axes], "controller", "joint", "status",
             "rmse_e", "max_abs_e_late", "rms_est_err", "rms_truth"]
    frame = pd.DataFrame({k: columns[k] for k in order})
    frame["seed"] = frame["seed"].astype("Int64")
    return frame
