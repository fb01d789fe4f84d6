"""CLI: ``softsole campaign --spec FILE [--out DIR] [--scheduler ADDRESS] [--workers N]``.

Runs (or resumes) a campaign (``cosim.campaign.runner``) and writes
``DIR/runs.parquet``, ``DIR/campaign.json``, ``DIR/campaign.md`` and its PNGs
(default DIR: ``out/campaign/<name>``). ``--spec``: a shipped campaign name
(``data/campaigns/``) or a path. Without ``--scheduler`` a
``dask.distributed.LocalCluster`` of ``--workers`` processes (default: one per
core) runs the walks; ``--workers 0`` runs them one after the other in this
process; ``--scheduler tcp://HOST:PORT`` submits them to an existing cluster.
Rerunning the same command skips the runs already in ``runs.parquet``;
``--max-runs N`` stops after N more runs (a campaign in chunks).
``--report-only`` rewrites the report from the table without running anything.

Exit status (``cosim.cli``'s codes): 0 when the runs asked for have their rows
(whether the walks succeeded is the campaign's result, not an error); 2 on a bad
spec or option (``--out`` included), before any walk; 3 if some runs ended in an
internal error (their rows say which; rerun with ``--retry-errors`` to redo them);
130 / 143 when interrupted by SIGINT / SIGTERM (the finished runs are kept: rerun
to resume).
"""

from __future__ import annotations

import sys

from sole_fem.cli_args import nonneg_int

_workers = nonneg_int("workers")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "campaign",
        help="a robustness campaign of many walks on Dask (resumable)",
        description="Run or resume a campaign of walks (data/campaigns/ or a TOML path) on a Dask "
        "LocalCluster or an existing cluster; writes runs.parquet, campaign.md and PNGs.",
    )
    p.add_argument("--spec", required=True, help="shipped campaign name (see data/campaigns) or a .toml path")
    p.add_argument("--out", default=None, help="output folder (default out/campaign/<name>)")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="address of an existing Dask scheduler (default: start a LocalCluster)",
    )
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="LocalCluster worker processes (default: one per core; 0: serial, in this process)",
    )
    p.add_argument(
        "--max-runs",
        type=_workers,
        default=None,
        metavar="N",
        help="run at most N of the pending runs now (a rerun goes on from there)",
    )
    p.add_argument("--retry-errors", action="store_true", help="also redo runs that ended in an internal error")
    p.add_argument("--report-only", action="store_true", help="rewrite the report from runs.parquet, run nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_campaign)


def cmd_campaign(args) -> int:
    from pathlib import Path

    from cosim.campaign.spec import load_spec
    from cosim.cli import EXIT_INTERNAL, EXIT_OK
    from sole_fem.atomic import check_output_dir

    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else Path("out") / "campaign" / spec.name
    check_output_dir(out)
    if args.report_only:
        from cosim.campaign.design import runs
        from cosim.campaign.report import write_report
        from cosim.campaign.store import RunStore

        tasks = runs(spec)
        by_id = RunStore(out / "runs.parquet").rows_by_id()
        rows = [by_id[t.run_id] for t in tasks if t.run_id in by_id]
        files = write_report(spec, rows, out, len(tasks))
        print(f"{spec.name}: {len(rows)} of {len(tasks)} runs; wrote {files[0]}")
        return EXIT_OK
    from cosim.campaign.runner import run_campaign

    try:
        res = run_campaign(
            spec,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not args.no_progress,
            retry_errors=args.retry_errors,
            max_runs=args.max_runs,
        )
    except KeyboardInterrupt:  # SIGINT, or SIGTERM (cosim.cli): it maps the exit status
        print(
            f"softsole campaign: the finished runs are in {out / 'runs.parquet'}: rerun the same command to resume",
            file=sys.stderr,
        )
        raise
    c = res.counts
    print(
        f"{spec.name}: {len(res.rows)} of {res.total} runs ({res.executed} now, {res.skipped} from before): "
        f"success {c['success']}, failed {c['failed']}, bad input {c['bad_input']}, error {c['error']}; "
        f"{res.wall_s:.0f} s"
    )
    print(f"wrote {out / 'runs.parquet'} and {out / 'campaign.md'}")
    return EXIT_INTERNAL if c["error"] else EXIT_OK
