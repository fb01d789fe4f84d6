"""cosim.ffrf_sole.convergence: the mode-convergence study and its files."""

from cosim.ffrf_sole import FFRFSoleConfig


def test_mode_convergence_study_converges_and_is_written(tmp_path):
    from cosim.ffrf_sole import mode_convergence, write_convergence

    rows = mode_convergence(FFRFSoleConfig(max_pitch=1.0), grids=((2, 2), (4, 3), (6, 4)), n_eigs=(0,))
    pitch = [r["tilt_y_ratio"] for r in rows]
    roll = [r["tilt_x_ratio"] for r in rows]
    assert pitch[0] > pitch[1] > pitch[2] > 1.0 and roll[0] > roll[1] > roll[2] > 1.0
    assert abs(pitch[2] - 1) < 0.06 and abs(roll[2] - 1) < 0.10
    assert all(abs(r["compression_ratio"] - 1) < 0.03 for r in rows)
    csv_path, png_path = write_convergence(rows, tmp_path)
    lines = open(csv_path).read().splitlines()
    assert len(lines) == 1 + len(rows) and lines[1].startswith("2x2,0,7,")
    assert open(png_path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
