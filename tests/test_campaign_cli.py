"""`softsole campaign`: registered, its options, --max-runs / --report-only, exit codes."""

from __future__ import annotations

import pytest

from cosim import cli


def test_registered_with_its_options():
    args = cli.build_parser().parse_args(
        [
            "campaign",
            "--spec",
            "smoke",
            "--out",
            "o",
            "--scheduler",
            "tcp://127.0.0.1:8786",
            "--max-runs",
            "3",
            "--retry-errors",
        ]
    )
    assert (args.spec, args.out, args.scheduler, args.max_runs, args.retry_errors) == (
        "smoke",
        "o",
        "tcp://127.0.0.1:8786",
        3,
        True,
    )
    assert cli.build_parser().parse_args(["campaign", "--spec", "smoke", "--workers", "0"]).workers == 0


@pytest.mark.parametrize(
    "argv",
    [
        ["campaign"],
        ["campaign", "--spec", "smoke", "--workers", "-2"],
        ["campaign", "--spec", "smoke", "--max-runs", "x"],
    ],
)
def test_bad_options_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2 and "usage: softsole campaign" in capsys.readouterr().err


def test_max_runs_0_and_report_only(tmp_path, capsys):
    """No run yet: the campaign folder has its metadata and a report saying 0 of 4."""
    import json

    assert cli.main(["campaign", "--spec", "smoke", "--out", str(tmp_path), "--max-runs", "0", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "smoke: 0 of 4 runs (0 now, 0 from before)" in out
    meta = json.loads((tmp_path / "campaign.json").read_text())
    assert meta["runs"] == 4 and meta["spec"]["name"] == "smoke" and meta["code"]
    assert "runs: 0 of 4 done (incomplete: rerun the same command to resume)" in (tmp_path / "campaign.md").read_text()
    (tmp_path / "campaign.md").unlink()
    assert cli.main(["campaign", "--spec", "smoke", "--out", str(tmp_path), "--report-only"]) == 0
    assert "smoke: 0 of 4 runs; wrote" in capsys.readouterr().out
    assert (tmp_path / "campaign.md").exists()
