"""Run folders: written first as running, completed or marked at the end, reruns refused
unless --overwrite (which removes the old run's files first), SIGINT / SIGTERM on a
real ``softsole walk`` leave a folder marked interrupted with the log up to that tick."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cosim import run_folder as rf
from cosim.run_folder import RunFolder, read_manifest, require_complete
from sole_fem.errors import InputError


@pytest.fixture(autouse=True)
def _forget_open_folders():
    yield
    rf._OPEN.clear()  # folders a test left running must not leak into the next test


def test_create_writes_a_running_manifest_first_and_finish_lists_the_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    f = RunFolder.create(tmp_path, "walk", inputs={"seed": 3}, command=["softsole", "walk"])
    m = read_manifest(tmp_path)
    assert m["status"] == "running" and m["kind"] == "walk" and m["inputs"] == {"seed": 3}
    assert m["preexisting"] == ["notes.txt"] and m["finished"] is None and m["pid"] == os.getpid()
    (tmp_path / "log.npz").write_bytes(b"x")
    (tmp_path / "replay.html").write_text("<html/>")  # written by code that knows nothing of run.json
    f.finish("complete")
    m = read_manifest(tmp_path)
    assert m["status"] == "complete" and m["finished"]
    assert m["files"] == ["log.npz", "replay.html"]  # not notes.txt (it was there before)
    assert require_complete(tmp_path)["status"] == "complete"
    with pytest.raises(InputError, match="run status 'running' is invalid"):
        f.finish("running")


def test_a_folder_holding_a_run_is_refused_unless_overwrite(tmp_path):
    f = RunFolder.create(tmp_path / "run", "walk")
    f.finish("complete")
    with pytest.raises(InputError, match=r"--out '.*run' holds a walk run \(status complete.*--overwrite"):
        RunFolder.create(tmp_path / "run", "walk")
    with pytest.raises(InputError, match="holds a walk run"):
        RunFolder.check(tmp_path / "run")
    assert RunFolder.check(tmp_path / "run", overwrite=True) == tmp_path / "run"


def test_overwrite_removes_every_file_the_old_run_wrote_and_keeps_the_rest(tmp_path):
    (tmp_path / "README.txt").write_text("kept")
    (tmp_path / "mine").mkdir()  # an unregistered subfolder: kept
    old = RunFolder.create(tmp_path, "walk")
    for name in ("log.npz", "fig8_grf.png", "replay.html", ".log.csv.abc.tmp"):
        (tmp_path / name).write_text("old")
    (old.subdir("vtk") / "right_sole_000000.vtu").write_text("old")
    child = RunFolder.create(tmp_path / "child", "walk")  # inside an open run: its child
    (tmp_path / "child" / "log.npz").write_text("old")
    child.finish("complete")
    # the old run dies here without finishing (status running)
    assert read_manifest(tmp_path)["children"] == ["child"]
    new = RunFolder.create(tmp_path, "walk", overwrite=True)
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["README.txt", "mine", "run.json"], left
    assert new.manifest["preexisting"] == ["README.txt", "mine"]
    new.finish("complete")


def test_a_folder_written_by_an_older_softsole_counts_as_a_run(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps({"scenario": "paper_flat", "files": ["x/fig8_cop.png"]}))
    for name in ("log.npz", "log.csv", "fig8_cop.png", "snapshots.png", ".log.csv.xyz.tmp"):
        (tmp_path / name).write_text("old")
    (tmp_path / "keep.txt").write_text("kept")
    with pytest.raises(InputError, match="older softsole"):
        RunFolder.create(tmp_path, "walk")
    with pytest.raises(InputError, match="has no run.json: .*older softsole: rerun it"):
        require_complete(tmp_path)
    RunFolder.create(tmp_path, "walk", overwrite=True).finish("complete")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt", "run.json"]


@pytest.mark.parametrize(
    "status, word",
    [
        ("running", "incomplete"),
        ("interrupted", "interrupted"),
        ("error", r"stopped by an error \(SolverError: Newton"),
    ],
)
def test_require_complete_refuses_unfinished_runs(tmp_path, status, word):
    f = RunFolder.create(tmp_path, "walk")
    if status != "running":
        f.finish(status, error="SolverError: Newton" if status == "error" else "")
    with pytest.raises(InputError, match=word):
        require_complete(tmp_path)


def test_require_complete_wants_the_right_kind_of_run(tmp_path):
    RunFolder.create(tmp_path / "a", "ablation").finish("complete")
    with pytest.raises(InputError, match="holds a 'ablation' run; allowed: a walk run"):
        require_complete(tmp_path / "a")
    with pytest.raises(InputError, match="does not exist"):
        require_complete(tmp_path / "nope")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "run.json").write_text("{not json")
    with pytest.raises(InputError, match="not a readable softsole run manifest"):
        require_complete(tmp_path / "bad")


def test_close_open_folders_marks_what_this_process_left_running(tmp_path):
    a = RunFolder.create(tmp_path / "a", "ablation")
    RunFolder.create(tmp_path / "a" / "w", "walk")
    done = rf.close_open_folders("interrupted", "KeyboardInterrupt")
    assert set(done) == {tmp_path / "a", tmp_path / "a" / "w"}
    assert read_manifest(tmp_path / "a")["status"] == "interrupted"
    assert read_manifest(tmp_path / "a" / "w")["error"] == "KeyboardInterrupt"
    assert a.status == "interrupted"


def test_bad_output_paths_are_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    for path, word in (
        ("", "is empty"),
        (tmp_path / "file", "is an existing file"),
        (tmp_path / "file" / "sub", "cannot be created or written"),
    ):
        with pytest.raises(InputError, match=word):
            RunFolder.create(path, "walk")
    with pytest.raises(InputError, match="must lie inside the run folder"):
        RunFolder.create(tmp_path / "ok", "walk").file("../escape")


# ------------------------------------------------------------------ real walks
def _short_scenario(tmp_path, seconds: float, name: str = "short_flat") -> Path:
    from cosim.scenario import SCENARIO_DIR

    src = (SCENARIO_DIR / "paper_flat.toml").read_text()
    p = tmp_path / f"{name}.toml"
    p.write_text(
        src.replace('name = "paper_flat"', f'name = "{name}"').replace(
            "settle_time = 2.0", f"settle_time = 2.0\nmax_time = {seconds}"
        )
    )
    return p


def _softsole():
    exe = Path(sys.executable).with_name("softsole")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "cosim.cli"]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_mid_walk_leaves_a_folder_marked_interrupted_with_the_log_so_far(tmp_path, sig, code):
    from cosim.logs import read_npz

    scenario = _short_scenario(tmp_path, 30.0)
    out = tmp_path / "run"
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    proc = subprocess.Popen(
        [*_softsole(), "walk", "--scenario", str(scenario), "--out", str(out), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        t0 = time.monotonic()
        while not (out / "run.json").exists() and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        assert read_manifest(out)["status"] == "running"  # written first, before any physics
        # signalled once the progress bar shows ticks done (a fixed sleep may end before the
        # first tick on a loaded machine); what was read of stderr is kept for the checks
        assert proc.stderr is not None
        head = []
        for line in proc.stderr:  # tqdm's carriage returns end lines in text mode
            head.append(line)
            if re.search(r"\| *[1-9]\d*/\d+ \[", line):
                break
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
        stderr = "".join(head) + stderr
    finally:
        proc.kill()
    assert proc.returncode == code, stderr[-2000:]
    assert f"{signal.Signals(sig).name} received" in stderr
    m = read_manifest(out)
    summary = json.loads((out / "summary.json").read_text())
    assert m["status"] == "interrupted" and summary["status"] == "interrupted"
    assert json.loads(stdout)["status"] == "interrupted"  # --json: still one object
    assert summary["success"] is False and "interrupted" in summary["failure"]
    n = summary["n_ticks"]
    assert 1 <= n < 6000  # stopped well before the 30 s (6000 ticks) it was asked for
    log = read_npz(out / "log.npz")
    assert len(log["truth.t"]) == len(log["ctrl.com_ref"]) == n  # up to that tick
    np.testing.assert_allclose(np.diff(log["truth.t"]), 0.005, atol=1e-9)
    assert summary["sim_time_s"] == pytest.approx(n * 0.005)
    names = {p.name for p in out.iterdir()}
    assert {"log.npz", "log.csv", "summary.json", "run.json"} <= names
    assert not [p for p in names if p.endswith(".png") or p.endswith(".tmp")], names  # no figures, no temporaries
    with pytest.raises(InputError, match="interrupted"):
        require_complete(out)


def test_rerun_refused_then_overwrite_removes_the_old_runs_files(tmp_path, capsys):
    from cosim import cli

    scenario = _short_scenario(tmp_path, 0.05)
    out = tmp_path / "run"
    argv = ["walk", "--scenario", str(scenario), "--out", str(out), "--no-progress"]
    assert cli.main(argv) == 1  # max_time cuts the plan short: not a success
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert "fig8_grf.png" in pngs
    first = read_manifest(out)
    assert first["status"] == "complete" and set(pngs) <= set(first["files"])
    capsys.readouterr()
    assert cli.main(argv + ["--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "holds a walk run (status complete" in err and "--overwrite" in err and len(err.splitlines()) == 1
    assert read_manifest(out)["started"] == first["started"]  # untouched
    assert cli.main(argv + ["--no-plots", "--overwrite"]) == 1
    assert not list(out.glob("*.png"))  # the old run's PNGs did not survive a --no-plots rerun
    m = read_manifest(out)
    assert m["status"] == "complete" and m["started"] >= first["started"] and "--overwrite" in m["command"]


def test_run_scenario_stops_at_the_tick_its_stop_asks_and_writes_the_log_to_there(tmp_path):
    from cosim.logs import read_npz
    from cosim.loop import run_scenario

    ticks = []
    res = run_scenario(
        "paper_flat", out_dir=tmp_path / "run", progress=False, stop=lambda: ticks.append(1) or len(ticks) >= 7
    )
    assert res.status == "interrupted" and res.n_ticks == 7 and not res.metrics.success
    assert read_manifest(tmp_path / "run")["status"] == "interrupted"
    log = read_npz(tmp_path / "run" / "log.npz")
    assert len(log["truth.t"]) == 7 and log["truth.t"][-1] == pytest.approx(6 * 0.005)
    assert not list((tmp_path / "run").glob("*.png"))


def test_without_a_stop_run_scenario_saves_then_raises_on_sigint(tmp_path, monkeypatch):
    from cosim import simulation
    from cosim.loop import run_scenario

    real = simulation.Simulation.advance
    calls = []

    def advance(self, q_cmd, duration=0.005):  # SIGINT arrives during the 5th tick
        calls.append(1)
        if len(calls) == 5:
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, q_cmd, duration)

    monkeypatch.setattr(simulation.Simulation, "advance", advance)
    with pytest.raises(KeyboardInterrupt):
        run_scenario("paper_flat", out_dir=tmp_path / "run", progress=False, plots=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["n_ticks"] == 5
    assert read_manifest(tmp_path / "run")["status"] == "interrupted"


def test_a_live_run_is_not_overwritten(tmp_path):
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        f = RunFolder.create(tmp_path, "walk")
        f.manifest["pid"] = sleeper.pid  # as if another process were writing it
        f._write()
        with pytest.raises(InputError, match=rf"is in use: a walk run .* is still running \(pid {sleeper.pid}\)"):
            RunFolder.create(tmp_path, "walk", overwrite=True)
    finally:
        sleeper.kill()
        sleeper.wait()
    RunFolder.create(tmp_path, "walk", overwrite=True)  # that process is gone: an abandoned run
