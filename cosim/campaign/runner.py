"""Run a campaign on Dask (``dask.distributed``), resumably, one row per walk.

``run_campaign(spec, out_dir, scheduler=None, workers=None)``:

- ``workers=0`` (and no scheduler): the runs one after the other in this process;
- no ``scheduler``: a ``dask.distributed.LocalCluster`` of ``workers`` processes
  (default: one per core), one thread each;
- ``scheduler="tcp://host:8786"``: the runs are submitted to that existing cluster
  (its workers need softsole installed; the scenarios travel with the tasks, so
  the workers need none of this machine's files).

Each run is :func:`execute_run`, a pure function of its task (scenario content,
mode, sole, factor values): the same row, bit for bit, serially or on any worker,
except the columns of :data:`VOLATILE` (wall times, where and when it ran). BLAS
is held to one thread inside every run (``threadpoolctl``), whatever the worker's
environment; the LocalCluster's workers also get ``OMP/OPENBLAS/MKL_NUM_THREADS=1``.

Rows stream into ``out_dir/runs.parquet`` (``cosim.campaign.store``) as runs
finish, in completion order. A rerun of the same command skips the runs that have a
row (``retry_errors=True`` also redoes those that ended in an internal error), so an
interrupted campaign loses only the runs that were in flight. A run that raises is
a row with its error, never a dead campaign.

The LocalCluster starts its workers with ``spawn``: a script that calls
``run_campaign`` with workers must do so under ``if __name__ == "__main__":``.

Outcome of a run (column ``outcome``, and ``exit_code`` as ``softsole walk``'s):
``success`` (0, the walk succeeded), ``failed`` (1, it ran and did not: fell,
stopped short, ended off target), ``bad_input`` (2, its parameters were refused),
``error`` (3, an internal failure: the simulator or controller raised, or the
worker died).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from cosim.campaign import design as design_mod
from cosim.campaign import factors as fx
from cosim.campaign.spec import CampaignSpec, load_spec
from cosim.campaign.store import RunStore

OUTCOMES = {"success": 0, "failed": 1, "bad_input": 2, "error": 3}
#: columns that depend on where and when a run ran, not on what it computed
VOLATILE = ("wall_time_s", "rtf", "run_wall_s", "worker", "finished_at")
VOLATILE_PREFIXES = ("wall_split_s.",)
_SUMMARY_SKIP = ("scenario", "mode", "sole", "controller", "seed", "out_dir", "files")
BLAS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def is_volatile(column: str) -> bool:
    return column in VOLATILE or column.startswith(VOLATILE_PREFIXES)


def _flatten(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict) and prefix not in ("perturbation",):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (list, tuple, dict)):
        out[prefix] = json.dumps(value, sort_keys=True, default=str)
    else:
        out[prefix] = value


def _display_ref(ref: str) -> str:
    """A scenario path as short as it can be for a command (relative to the cwd)."""
    if not (ref.endswith(".toml") or "/" in ref):
        return ref
    try:
        return os.path.relpath(ref)
    except ValueError:
        return ref


def base_row(task: dict, scenario) -> dict:
    """The identity part of a run's row: ids, scenario, mode, sole, factor values,
    the reproducing command."""
    row = {
        "run_id": task["run_id"],
        "campaign": task["campaign"],
        "sample": task["sample"],
        "scenario": scenario.name,
        "mode": task["mode"],
        "sole": task["sole"],
        "controller": task.get("controller", "default"),
        "code": task.get("code", ""),
    }
    for name in task["factor_names"]:
        row[name] = task["params"].get(name)
    row["command"] = task.get("command") or fx.walk_command(
        _display_ref(task["scenario_ref"]),
        task["mode"],
        task["sole"],
        task["params"],
        scenario,
        task.get("controller", "default"),
    )
    return row


def execute_run(task: dict, scenario) -> dict:
    """Run one walk of a campaign (a pure function of ``task`` and ``scenario``) and
    return its row: identity, factor values, every ``summary.json`` metric, outcome,
    error text, wall time, worker, finish time. Never raises for a run's own failure."""
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    row = base_row(task, scenario)
    try:
        with threadpool_limits(limits=1):
            from cosim.loop import run_scenario

            args = fx.walk_arguments(task["params"], scenario)
            res = run_scenario(
                scenario,
                mode=task["mode"],
                sole=task["sole"],
                out_dir=None,
                progress=False,
                plots=False,
                controller=task.get("controller", "default"),
                **args,
            )
        summary = res.summary()
        for k, v in summary.items():
            if k not in _SUMMARY_SKIP and k not in row:  # a factor column keeps the sample's value
                _flatten(k, v, row)
        if summary.get("error"):
            outcome = "error"
        else:
            outcome = "success" if summary["success"] else "failed"
    except ValueError as exc:
        outcome = "bad_input"
        row.update(success=False, error=f"ValueError: {exc}")
    except Exception as exc:  # an internal failure is a row, not a dead campaign
        outcome = "error"
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" (at {Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        row.update(success=False, error=f"{type(exc).__name__}: {exc}{where}")
    row["outcome"] = outcome
    row["exit_code"] = OUTCOMES[outcome]
    row["run_wall_s"] = time.perf_counter() - t0
    row["worker"] = f"{platform.node()}:{os.getpid()}"
    row["finished_at"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    return row


def lost_run_row(task: dict, scenario, exc: BaseException) -> dict:
    """The row of a run whose worker failed to return it (e.g. the worker died)."""
    row = base_row(task, scenario)
    row.update(
        success=False,
        error=f"{type(exc).__name__}: {exc}",
        outcome="error",
        exit_code=OUTCOMES["error"],
        run_wall_s=float("nan"),
        worker="",
        finished_at=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    )
    return row


@dataclass
class CampaignResult:
    """What ``run_campaign`` did: ``total`` runs in the design, ``skipped`` (had a
    row already), ``executed`` now; ``rows`` (the campaign's rows, design order);
    ``files`` written (table, report, PNGs); ``wall_s``."""

    spec: CampaignSpec
    out_dir: Path
    total: int
    skipped: int
    executed: int
    rows: list = field(repr=False, default_factory=list)
    files: list = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def counts(self) -> dict:
        out = {k: 0 for k in OUTCOMES}
        for r in self.rows:
            out[r["outcome"]] += 1
        return out


class _Progress:
    """tqdm bar: runs done / total, running success rate."""

    def __init__(self, total: int, done_rows: list, enabled: bool, name: str):
        from tqdm import tqdm

        self.ok = sum(1 for r in done_rows if r.get("outcome") == "success")
        self.n = len(done_rows)
        self.bar = tqdm(
            total=total, initial=self.n, unit="run", desc=name, disable=not enabled, dynamic_ncols=True, smoothing=0.1
        )
        self._postfix()

    def _postfix(self):
        rate = f"{100 * self.ok / self.n:.0f}%" if self.n else "-"
        self.bar.set_postfix_str(f"success {rate} ({self.ok}/{self.n})")

    def update(self, row: dict):
        self.n += 1
        self.ok += row.get("outcome") == "success"
        self._postfix()
        self.bar.update(1)

    def close(self):
        self.bar.close()


def _task_dict(spec: CampaignSpec, t: design_mod.RunTask, scenario, code: str = "") -> dict:
    d = t.to_dict()
    d["campaign"] = spec.name
    d["factor_names"] = [f.name for f in spec.factors]
    d["code"] = code  # the submitting checkout's version, recorded in the row
    # the command as the user can type it here (a worker elsewhere has another folder)
    d["command"] = fx.walk_command(
        _display_ref(t.scenario_ref),
        t.mode,
        t.sole,
        t.params,
        scenario,
        _display_ref(t.controller) if t.controller.endswith(".toml") else t.controller,
    )
    return d


def _make_client(scheduler: str | None, workers: int | None):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    n = workers if workers else (os.cpu_count() or 1)
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", env=dict(BLAS_ENV)
    )
    return Client(cluster), cluster


def run_campaign(
    spec,
    out_dir=None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    retry_errors: bool = False,
    report: bool = True,
    max_runs: int | None = None,
    on_row=None,
) -> CampaignResult:
    """Run (or resume) a campaign; see the module docstring. ``spec``: a
    ``CampaignSpec``, a shipped name or a path; ``out_dir`` default
    ``out/campaign/<name>``; ``max_runs``: run at most that many of the pending
    runs now (the first ones in design order; a rerun goes on from there);
    ``on_row(row)`` is called after each row is stored."""
    wall0 = time.perf_counter()
    spec = spec if isinstance(spec, CampaignSpec) else load_spec(spec)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise ValueError(f"workers = {workers!r} is invalid; allowed: an integer >= 0 (0: serial)")
    if max_runs is not None and (isinstance(max_runs, bool) or not isinstance(max_runs, int) or max_runs < 0):
        raise ValueError(f"max_runs = {max_runs!r} is invalid; allowed: an integer >= 0")
    if scheduler is not None and workers:
        raise ValueError("give either a scheduler address (its cluster has its workers) or workers, not both")
    out = Path(out_dir) if out_dir is not None else Path("out") / "campaign" / spec.name
    scenarios = spec.load_scenarios()
    by_ref = dict(zip(spec.scenario_refs(), scenarios))
    tasks = design_mod.runs(spec, scenarios)
    ids = {t.run_id for t in tasks}
    store = RunStore(out / "runs.parquet")
    foreign = [rid for rid in store.run_ids() if rid not in ids]
    if foreign:
        raise ValueError(
            f"{out / 'runs.parquet'} holds {len(foreign)} runs that are not in campaign "
            f"{spec.name!r} as it is now (another spec, or an edited spec or scenario); "
            "give another --out or remove that folder"
        )
    code = _code_version()
    _write_meta(out, spec, len(tasks), code)
    done = store.rows_by_id()
    pending = [t for t in tasks if t.run_id not in done or (retry_errors and done[t.run_id].get("outcome") == "error")]
    skipped = len(tasks) - len(pending)
    if max_runs is not None:
        pending = pending[:max_runs]
    redo = {t.run_id for t in pending}
    bar = _Progress(
        len(tasks), [done[t.run_id] for t in tasks if t.run_id in done and t.run_id not in redo], progress, spec.name
    )

    def store_row(row):
        store.add(row)
        bar.update(row)
        if on_row is not None:
            on_row(row)

    executed = 0
    try:
        if workers == 0 and not scheduler:
            for t in pending:
                sc = by_ref[t.scenario_ref]
                store_row(execute_run(_task_dict(spec, t, sc, code), sc))
                executed += 1
        elif pending:
            executed = _run_on_dask(spec, pending, by_ref, scheduler, workers, store_row, code)
    finally:
        bar.close()
    rows_by_id = store.rows_by_id()
    rows = [rows_by_id[t.run_id] for t in tasks if t.run_id in rows_by_id]
    result = CampaignResult(spec, out, len(tasks), skipped, executed, rows, files=[out / "runs.parquet"])
    if report:
        from cosim.campaign.report import write_report

        result.files += write_report(spec, rows, out, len(tasks))
    result.wall_s = time.perf_counter() - wall0
    return result


def _run_on_dask(spec, pending, by_ref, scheduler, workers, store_row, code: str) -> int:
    from dask.distributed import as_completed

    client, cluster = _make_client(scheduler, workers)
    executed = 0
    futures = {}
    try:
        for t in pending:
            task = _task_dict(spec, t, by_ref[t.scenario_ref], code)
            fut = client.submit(
                execute_run, task, by_ref[t.scenario_ref], key=f"softsole-run-{spec.name}-{t.run_id}", pure=False
            )
            futures[fut.key] = (fut, task)
        for fut in as_completed([f for f, _ in futures.values()]):
            task = futures[fut.key][1]
            try:
                row = fut.result()
            except Exception as exc:  # the worker died or the task could not run
                row = lost_run_row(task, by_ref[task["scenario_ref"]], exc)
            store_row(row)
            executed += 1
    finally:
        for fut, _ in futures.values():
            fut.cancel()
        client.close()
        if cluster is not None:
            cluster.close()
    return executed


def _code_version() -> str:
    """softsole's git commit (with '+dirty' for local changes), or its package version."""
    import subprocess

    here = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        if rev:
            return rev + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("softsole")
    except PackageNotFoundError:
        return "unknown"


def _write_meta(out: Path, spec: CampaignSpec, n_runs: int, code: str) -> None:
    """``out/campaign.json``: the spec as run, the number of runs, the code version
    of this invocation (each row also records the version that ran it)."""
    from cosim.campaign.report import shown_path
    from cosim.logs import write_json

    spec_file = shown_path(spec.path) if spec.path else ""
    write_json(out / "campaign.json", {"spec": spec.to_dict(), "spec_file": spec_file, "runs": n_runs, "code": code})
