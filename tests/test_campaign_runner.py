"""cosim.campaign.runner: the smoke campaign serially, interrupted and resumed, and on a
2-worker LocalCluster — one row per run, the same table bit for bit."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from cosim.campaign.design import runs
from cosim.campaign.runner import OUTCOMES, execute_run, is_volatile, run_campaign
from cosim.campaign.spec import load_spec
from cosim.campaign.store import read_rows, same_rows


def _n_rows(path) -> int:
    try:
        return len(read_rows(path))
    except Exception:  # not written yet
        return 0


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """``softsole campaign --spec smoke --workers 0`` killed (SIGKILL) once 2 runs are
    stored, then the same campaign resumed."""
    out = tmp_path_factory.mktemp("smoke_serial")
    table = out / "runs.parquet"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cosim.cli",
            "campaign",
            "--spec",
            "smoke",
            "--out",
            str(out),
            "--workers",
            "0",
            "--no-progress",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 300
        while _n_rows(table) < 2:
            if proc.poll() is not None:
                raise AssertionError(f"the campaign ended early: {proc.stderr.read().decode()[-2000:]}")
            if time.monotonic() > deadline:
                raise AssertionError("no 2 runs within 300 s")
            time.sleep(0.2)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
        proc.stderr.close()
    before = read_rows(table)
    result = run_campaign("smoke", out, workers=0, progress=False)
    return before, result, read_rows(table)


def test_interrupted_campaign_resumes_without_redoing_runs(interrupted):
    before, result, after = interrupted
    total = len(runs(load_spec("smoke")))
    assert total == 4 and 2 <= len(before) < total
    assert result.skipped == len(before) and result.executed == total - len(before)
    assert len(after) == total and len({r["run_id"] for r in after}) == total  # no duplicate rows
    by_id = {r["run_id"]: r for r in after}
    for r in before:  # the finished runs were kept, not redone
        assert by_id[r["run_id"]]["finished_at"] == r["finished_at"]
        assert by_id[r["run_id"]]["worker"] == r["worker"]
    assert (result.out_dir / "campaign.md").exists() and (result.out_dir / "campaign.json").exists()
    md = (result.out_dir / "campaign.md").read_text()
    assert "runs: 4 of 4 done" in md
    for r in after:
        assert r["outcome"] in OUTCOMES and r["exit_code"] == OUTCOMES[r["outcome"]]
        assert r["command"].startswith("softsole walk --scenario data/campaigns/scenarios/smoke_step.toml") or r[
            "command"
        ].startswith("softsole walk --scenario ")
        assert f"--terrain-seed {r['terrain_seed']}" in r["command"]
        if r["outcome"] != "success":
            assert r["run_id"] in md and r["command"] in md  # every failure listed with its command
    rerun = run_campaign("smoke", result.out_dir, workers=0, progress=False)
    assert rerun.executed == 0 and rerun.skipped == total


def test_smoke_on_a_2_worker_cluster_is_the_serial_table(interrupted, tmp_path):
    _, _, serial = interrupted
    result = run_campaign("smoke", tmp_path, workers=2, progress=False)
    assert result.executed == 4
    cluster = read_rows(tmp_path / "runs.parquet")
    assert same_rows(serial, cluster, ignore=is_volatile) == []
    assert len({r["worker"] for r in cluster}) == 2  # both workers ran walks
    assert {r["worker"] for r in cluster}.isdisjoint({r["worker"] for r in serial})
    compared = set(cluster[0]) - {c for c in cluster[0] if is_volatile(c)}
    assert {"com_rms_error_m", "success", "push_impulse_applied_Ns", "min_pelvis_height_m"} <= compared


def test_a_run_that_raises_is_a_row(tmp_path):
    spec = load_spec("smoke")
    sc = spec.load_scenarios()[0]
    task = {
        "run_id": "x",
        "campaign": "smoke",
        "sample": 0,
        "scenario": "smoke_step",
        "scenario_ref": spec.scenario_refs()[0],
        "mode": "closed_loop",
        "sole": "bed",
        "params": {"stone_max": 0.005},
        "factor_names": ["stone_max"],
    }
    row = execute_run(task, sc)
    assert row["outcome"] == "bad_input" and row["exit_code"] == 2 and row["success"] is False
    assert "stone_max = 0.005 m is below the scenario's stone_min" in row["error"]


def test_rows_of_another_design_are_refused(tmp_path, interrupted):
    import shutil

    _, result, _ = interrupted
    shutil.copy(result.out_dir / "runs.parquet", tmp_path / "runs.parquet")
    other = tmp_path / "other.toml"
    other.write_text(
        load_spec("smoke")
        .path.read_text()
        .replace('name = "smoke"', 'name = "other"')
        .replace('scenario = "scenarios/', f'scenario = "{load_spec("smoke").path.parent}/scenarios/')
        .replace("levels = [1.0]", "levels = [2.0]")
    )
    with pytest.raises(ValueError, match="holds 4 runs that are not in campaign 'other'"):
        run_campaign(other, tmp_path, workers=0, progress=False)
    with pytest.raises(ValueError, match="workers = -1 is invalid"):
        run_campaign("smoke", tmp_path, workers=-1)


def test_an_existing_cluster_by_its_address(interrupted, tmp_path):
    """``scheduler=ADDRESS`` submits to a cluster that is already running (here a
    1-worker LocalCluster started by the test): its row is the serial one."""
    from dask.distributed import LocalCluster

    _, _, serial = interrupted
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        result = run_campaign(
            "smoke", tmp_path, scheduler=cluster.scheduler_address, progress=False, max_runs=1, report=False
        )
        assert len(cluster.scheduler_info["workers"]) == 1  # the campaign left the cluster running
    assert result.executed == 1 and len(result.rows) == 1
    row = result.rows[0]
    assert (
        same_rows(
            [r for r in serial if r["run_id"] == row["run_id"]],
            read_rows(tmp_path / "runs.parquet"),
            ignore=is_volatile,
        )
        == []
    )
    with pytest.raises(ValueError, match="give either a scheduler address"):
        run_campaign("smoke", tmp_path, scheduler=cluster.scheduler_address, workers=2)
