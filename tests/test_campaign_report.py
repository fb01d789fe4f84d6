"""cosim.campaign.report: the tables, envelopes, paired modes and failures of campaign.md, from given rows."""

from __future__ import annotations

from cosim.campaign.report import write_report
from cosim.campaign.spec import spec_from_dict


def _push_rows():
    """Closed loop survives up to 4 N·s forward and 2 N·s sideways; open loop 2 and none."""
    survive = {("closed_loop", 0.0): 4.0, ("closed_loop", 90.0): 2.0, ("open_loop", 0.0): 2.0, ("open_loop", 90.0): 0.0}
    rows = []
    for d in (0.0, 90.0):
        for imp in (2.0, 4.0, 6.0):
            for mode in ("closed_loop", "open_loop"):
                good = imp <= survive[(mode, d)]
                rows.append(
                    {
                        "run_id": f"r{d}-{imp}-{mode}",
                        "sample": 0,
                        "scenario": "paper_flat",
                        "mode": mode,
                        "sole": "bed",
                        "push_direction": d,
                        "push_phase": "ssp",
                        "push_impulse": imp,
                        "outcome": "success" if good else "failed",
                        "success": good,
                        "fell": not good,
                        "failure": "" if good else "plan not completed; fell (pelvis 0.4 m < 0.5 m)",
                        "error": "",
                        "sim_time_s": 18.0 if good else 7.25,
                        "terrain": "flat",
                        "run_wall_s": 12.0,
                        "command": f"softsole walk --scenario paper_flat --mode {mode} "
                        f"--sole bed --seed 0 --set push_impulse={imp!r} --set push_direction={d!r}",
                    }
                )
    for k, r in enumerate(rows):  # one sample per (direction, impulse)
        r["sample"] = k // 2
    return rows


def test_push_report(tmp_path):
    spec = spec_from_dict(
        {
            "name": "push",
            "scenario": "paper_flat",
            "modes": ["closed_loop", "open_loop"],
            "design": "grid",
            "factors": {
                "push_direction": {"levels": [0.0, 90.0]},
                "push_phase": {"levels": ["ssp"]},
                "push_impulse": {"levels": [2.0, 4.0, 6.0]},
            },
        },
        path=tmp_path / "push.toml",
    )
    rows = _push_rows()
    files = write_report(spec, rows, tmp_path, n_total=12)
    md = (tmp_path / "campaign.md").read_text()
    assert "runs: 12 of 12 done" in md
    assert "| paper_flat | closed_loop | bed | 6 | 50 % [19, 81] (3/6) |" in md
    assert "| paper_flat | closed_loop | bed | 0 | ssp | 4 | 6 |" in md
    assert "| paper_flat | closed_loop | bed | 90 | ssp | 2 | 4 |" in md
    assert "| paper_flat | open_loop | bed | 90 | ssp | — | 2 |" in md
    # paired: closed walks 3 samples, open 1 of them, never open alone
    assert "| paper_flat | bed | closed_loop | open_loop | 1 | 2 | 0 | 3 | 0.5 |" in md
    assert md.count("**fell at 7.25 s**") == 8
    for r in rows:
        if not r["success"]:
            assert f"`{r['command']}`" in md
    names = {p.name for p in files}
    assert {"campaign.md", "push_envelope.png", "success_push_direction.png", "success_push_impulse.png"} <= names
    assert "success_push_phase.png" not in names  # a factor held at one level has no plot
    for p in files:
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000


def test_mismatch_envelope(tmp_path):
    spec = spec_from_dict(
        {
            "name": "mis",
            "scenario": "paper_gravel",
            "design": "lhs",
            "samples": 6,
            "factors": {"payload": {"range": [0.0, 4.0]}, "tp_scale": {"range": [0.5, 1.5]}},
        },
        path=tmp_path / "mis.toml",
    )
    values = [(0.0, 1.2), (1.0, 0.6), (2.5, 1.0), (3.1, 0.9), (3.6, 1.4), (0.4, 0.55)]
    rows = []
    for i, (p, tp) in enumerate(values):
        good = p < 3.0 and tp > 0.58
        rows.append(
            {
                "run_id": f"m{i}",
                "sample": i,
                "scenario": "paper_gravel",
                "mode": "closed_loop",
                "sole": "bed",
                "payload": p,
                "tp_scale": tp,
                "outcome": "success" if good else "failed",
                "success": good,
                "fell": not good,
                "failure": "" if good else "fell",
                "error": "",
                "terrain": "gravel",
                "command": f"softsole walk ... {i}",
            }
        )
    write_report(spec, rows, tmp_path, n_total=6)
    md = (tmp_path / "campaign.md").read_text()
    assert "| `payload` | paper_gravel | closed_loop | bed | [0, 0.4) | 0 … 2.5 |" in md
    # conservative: the failure at T_p x 0.9 (with 3.1 kg) bounds the T_p window too
    assert "| `tp_scale` | paper_gravel | closed_loop | bed | (0.9, 1.4) | 0.6 … 1.2 |" in md
    assert (tmp_path / "mismatch.png").exists()
    assert "[0, 0.8)" in md  # payload bins: 5 equal bins over the range


def test_shipped_spec_shown_relative_to_the_repo(tmp_path):
    """A shipped spec's report names it data/campaigns/NAME.toml, the same on every
    machine; a spec elsewhere keeps its path."""
    from cosim.campaign.spec import load_spec

    spec = load_spec("smoke")
    write_report(spec, [], tmp_path, n_total=4)
    md = (tmp_path / "campaign.md").read_text()
    assert "- spec: `data/campaigns/smoke.toml`" in md
    assert str(spec.path) not in md
    own = spec_from_dict(
        {"name": "own", "scenario": "paper_flat", "design": "grid", "factors": {"noise_seed": {"levels": [0]}}},
        path=tmp_path / "own.toml",
    )
    write_report(own, [], tmp_path, n_total=1)
    assert f"- spec: `{tmp_path / 'own.toml'}`" in (tmp_path / "campaign.md").read_text()


def test_metrics_of_the_walks_that_succeeded(tmp_path):
    """Median / 95th percentile / max per cell, over the successful runs only (a fall's
    errors are left out), in the units shown."""
    spec = spec_from_dict(
        {"name": "m", "scenario": "paper_flat", "design": "grid", "factors": {"noise_seed": {"levels": [0]}}},
        path=tmp_path / "m.toml",
    )
    rows = []
    for k in range(5):  # final COM errors 1..5 mm; the falls' 80 cm must not count
        rows.append(
            {
                "run_id": f"s{k}",
                "sample": k,
                "scenario": "paper_flat",
                "mode": "closed_loop",
                "sole": "bed",
                "outcome": "success",
                "success": True,
                "final_com_error_m": 0.001 * (k + 1),
                "tilt_clamp_fraction": 0.01,
            }
        )
    rows.append(
        {
            "run_id": "f",
            "sample": 5,
            "scenario": "paper_flat",
            "mode": "closed_loop",
            "sole": "bed",
            "outcome": "failed",
            "success": False,
            "final_com_error_m": 0.8,
            "failure": "fell",
            "command": "softsole walk",
        }
    )
    write_report(spec, rows, tmp_path, n_total=6)
    md = (tmp_path / "campaign.md").read_text()
    line = next(x for x in md.splitlines() if x.startswith("| paper_flat | closed_loop | bed | 5 | 0.30"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[4] == "0.30 / 0.48 / 0.50"  # cm: median 3 mm, p95 4.8 mm, max 5 mm
    assert cells[5] == "—"  # no COM RMS in these rows
    assert cells[8] == "1.00 / 1.00 / 1.00"  # % of loaded ticks
