"""Every script in examples/ runs with its short settings and passes its own checks
(each exits 1 when a number it checks is off), and writes what it says it writes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

CASES = {
    "own_sole_stiffness.py": ["sole_model.json", "outline.png"],
    "fem_vs_linear.py": ["fem_vs_linear.png", "fem_vs_linear.json"],
    "custom_plan_on_gravel.py": [
        "fig8_zmp_com_x.png",
        "fig8_zmp_com_y.png",
        "fig8_grf.png",
        "fig8_cop.png",
        "metrics.json",
    ],
    "foam_stiffness_sweep.py": ["sweep.json", "sweep.png"],
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs_short_and_checks_itself(script, tmp_path):
    env = {
        **os.environ,
        "SOFTSOLE_EXAMPLE_SHORT": "1",
        "MPLBACKEND": "Agg",
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--out", str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "checks passed" in p.stdout
    for name in CASES[script]:
        f = tmp_path / name
        assert f.exists() and f.stat().st_size > 0, name
        if name.endswith(".json"):
            json.loads(f.read_text())
