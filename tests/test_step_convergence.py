import numpy as np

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
