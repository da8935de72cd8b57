"""`usde.sweep` from Python: the local backend gives `usde sweep`'s sweep.csv (and its
sweep.parquet, read by pyarrow, holds the same table), and the Ray
backend (a local Ray cluster with 2 worker CPUs, the grid split into chunks run as Ray tasks)
gives the same table, row for row."""

import os
import pathlib
import subprocess

import numpy as np
import pandas as pd
import pytest

import usde

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
GRID = {"gains.k": [0.01, 0.05], "gains.sigma": [20.0, 50.0]}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """paper-exp-sine, 3 s long, with encoder noise so that the seeds matter."""
    text = (ROOT / "scenarios" / "paper-exp-sine.toml").read_text()
    text = text.replace("duration = 10.0", "duration = 3.0").replace("[sensor]\n", "[sensor]\nnoise_std = 1e-4\n")
    path = tmp_path_factory.mktemp("sweep") / "sine.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def local(scenario):
    return usde.sweep(scenario, GRID, seeds=2)


def test_the_local_table_is_the_clis(local, scenario, tmp_path):
    assert list(local.columns) == ["point", "seed", "gains.k", "gains.sigma", "controller", "joint",
                                   "status", "rmse_e", "max_abs_e_late", "rms_est_err", "rms_truth"]
    assert len(local) == 8 * 5 * 2
    out = tmp_path / "cli"
    subprocess.run([BIN, "sweep", str(scenario), "--set", "gains.k=0.01,0.05", "--set",
                    "gains.sigma=20,50", "--seeds", "2", "--out", str(out)],
                   check=True, capture_output=True)
    cli = pd.read_csv(out / "sweep.csv")
    assert list(cli.columns) == list(local.columns)
    # sweep.parquet, read by pyarrow (an independent reader), is the same table.
    pd.testing.assert_frame_equal(pd.read_parquet(out / "sweep.parquet"), cli, check_dtype=False)
    pd.testing.assert_frame_equal(cli.drop(columns=["seed"]), local.drop(columns=["seed"]),
                                  check_dtype=False, rtol=1e-15, atol=0)
    assert (cli["seed"].to_numpy() == local["seed"].to_numpy()).all()
    # Seeds matter (noise), sigma does not matter to the USDE, and PD has no estimate.
    usde_rows = local[(local.controller == "usde") & (local.joint == 1) & (local["gains.k"] == 0.05)]
    assert len(usde_rows) == 4 and usde_rows["rms_est_err"].nunique() == 2
    assert local[local.controller == "pd"]["rms_est_err"].isna().all()


def test_ray_gives_the_same_table(local, scenario):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True,
             log_to_driver=False, runtime_env={"env_vars": {"RAY_DEDUP_LOGS": "0"}})
    try:
        assert ray.cluster_resources()["CPU"] == 2
        remote = usde.sweep(scenario, GRID, seeds=2, backend="ray", chunks=3)
    finally:
        ray.shutdown()
    pd.testing.assert_frame_equal(remote, local)


def test_bad_sweeps_raise_one_line_errors(scenario):
    with pytest.raises(ValueError, match="unknown field `kk`"):
        usde.sweep(scenario, {"gains.kk": [1.0]})
    with pytest.raises(ValueError, match="backend"):
        usde.sweep(scenario, GRID, backend="spark")
    with pytest.raises(RuntimeError, match="ray.init"):
        import ray
        if ray.is_initialized():
            ray.shutdown()
        usde.sweep(scenario, GRID, backend="ray")
