import numpy as np
import pytest

from cosim.step_convergence import walk_contacts


def test_contact_forces_the_controller_samples_converge_in_the_step_size():
    """The first 3 s of paper_flat (weight shift and the right foot's lift-off), at
    h = 1 ms (the default), 0.5 ms and 0.25 ms: per foot, the RMS difference of F_z
    at the 5 ms ticks from h = 0.25 ms is ≤ 2 % of the foot's mean load, smaller at
    0.5 ms than at 1 ms (first order); the CoP, where the foot carries ≥ F_z0/4,
    within 2 % of the foot length RMS."""
    ref = walk_contacts(2.5e-4, 3.0)[0]
    rms = {}
    for h in (1e-3, 5e-4):
        a = walk_contacts(h, 3.0)[0]
        for k in range(2):
            fz, fr = a[:, 3 * k], ref[:, 3 * k]
            rms[h, k] = np.sqrt(np.mean((fz - fr) ** 2)) / fr.mean()
            loaded = (fr > 191.3 / 4) & (fz > 191.3 / 4)
            dc = np.hypot(*(a[loaded, 3 * k + 1 : 3 * k + 3] - ref[loaded, 3 * k + 1 : 3 * k + 3]).T)
            assert np.sqrt(np.mean(dc**2)) < 0.02 * 0.224, (h, k)
    for k in range(2):
        assert rms[1e-3, k] < 0.02, rms
        assert rms[5e-4, k] < rms[1e-3, k], rms


def test_the_whole_walk_study_writes_its_files_and_refuses_bad_steps(tmp_path):
    import json

    from cosim.step_convergence import main

    assert (
        main(["--out", str(tmp_path), "--scenario", "paper_flat", "--steps", "1e-3", "5e-4", "--seconds", "0.3"]) == 0
    )
    data = json.loads((tmp_path / "step_convergence.json").read_text())
    assert data["reference_h_s"] == 5e-4 and data["command"].endswith("--seconds 0.3")
    (sc,) = data["scenarios"]
    assert sc["seconds"] == pytest.approx(0.3) and [r["foot"] for r in sc["rows"]] == ["right", "left"]
    for r in sc["rows"]:
        # standing on both feet: each carries about half the weight, and the steps agree
        assert 150 < r["mean_load_N"] < 230 and r["fz_rms_over_mean_load"] < 0.02
    assert "| paper_flat | 1 | right |" in (tmp_path / "step_convergence.md").read_text()
    assert (tmp_path / "step_convergence_paper_flat.png").stat().st_size > 5000
    for bad in (["--steps", "1e-3"], ["--steps", "1e-3", "0"], ["--steps", "5e-4", "2.5e-4"], ["--seconds", "-1"]):
        with pytest.raises(SystemExit):
            main(["--out", str(tmp_path / "x"), *bad])
    assert not (tmp_path / "x").exists()


def test_an_out_that_is_a_file_is_refused_before_any_walk(refuses_out_file):
    from cosim.step_convergence import main

    refuses_out_file(main, "--seconds", "0.1")
