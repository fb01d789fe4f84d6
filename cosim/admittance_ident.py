"""How the co-simulated robot answers the foot admittance: step responses and loop margins
(docs/stabilizer.md §4).

The admittance (``walking_control.admittance``) inverts the sole model J(F_z) and drives
each μ row with the discrete law δ_{k+1} = δ_k − λ_a dt J⁻¹ (μ^c − μ_k). Whether that loop
is stable depends on what the robot really does with a commanded foot offset: the
whole-body QP, the servos' interpolation over the tick and the joints' compliance come
between the command and the sole. ``identify`` measures it: the robot stands on the
scenario's terrain with noise-free sensors, the controller runs as usual except that the
admittance is replaced by offset *steps* (θ_y → CoP x, θ_x → CoP y, p_z → F_z) on one foot
in double support and on the stance foot in single support, and each row's response is
recorded tick by tick, normalized by the sole model's prediction J(μ0) Δδ.

``fit_fopdt`` fits each normalized response with a first-order lag plus dead time,
``r (1 − exp(−(k − d) dt / τ))`` for k > d (static ratio r of robot to model, extra dead
time d ticks beyond the ideal one-tick loop, lag τ), over the first ``fit_window`` s
— the time scale of the tick-rate chatter; the slower whole-body motion that follows
(in single support the CoP even reverses: the body rotates about the ankle) is outside
the admittance's bandwidth and not part of the fit.

``walking_control.admittance_margins.cop_loop_radius(g, r, d, τ, dt)`` then gives the spectral
radius of the sampled loop with that plant, and ``margins`` the gain margin of a pole
λ_a on each identified row: the factor by which the robot could be stiffer (at the 5 ms
scale) than identified before the loop goes unstable.

Public API: ``identify(scenario, steps=None, noise="none") -> Identification``,
``fit_fopdt(response, dt)``, ``margins(identification, lambda_a)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Identification", "identify", "fit_fopdt", "margins", "DEFAULT_STEPS"]

#: (phase, foot index, offset component, size, μ row): θ_y → x_CoP (row 3), θ_x → y_CoP
#: (row 4), p_z → F_z (row 2); the DSP steps on the right foot, the SSP ones on the left
#: (stance) foot while the right foot swings in place.
DEFAULT_STEPS = (
    ("dsp", 0, 4, 1e-3, 3),
    ("dsp", 0, 3, 1e-3, 4),
    ("dsp", 0, 2, -2e-4, 2),
    ("ssp", 1, 4, 1e-3, 3),
    ("ssp", 1, 3, 1e-3, 4),
    ("ssp", 1, 2, -2e-4, 2),
)
ROWS = {2: "F_z", 3: "x_CoP", 4: "y_CoP"}


@dataclass
class Identification:
    """Per step: phase, foot, row name, load F_z (N), normalized response (ticks 1..n,
    robot / model), and its FOPDT fit (r, d ticks, τ s)."""

    dt: float
    steps: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "dt": self.dt,
            "steps": [{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in s.items()} for s in self.steps],
        }


def fit_fopdt(response, dt: float, max_delay: int = 6) -> tuple:
    """(r, d, τ): least-squares fit of r (1 − exp(−(k − d) dt / τ)) to a step response
    sampled at ticks k = 1..n (the ideal loop sees a step at tick 1); d in 0..max_delay."""
    y = np.asarray(response, dtype=float)
    k = np.arange(1, len(y) + 1)
    best = None
    for d in range(max_delay + 1):
        for tau in np.geomspace(1e-3, 0.2, 60):
            basis = np.where(k > d, 1.0 - np.exp(-(k - d) * dt / tau), 0.0)
            den = float(basis @ basis)
            if den <= 0:
                continue
            r = float(basis @ y) / den
            res = float(np.sum((y - r * basis) ** 2))
            if best is None or res < best[0]:
                best = (res, r, d, float(tau))
    if best is None:
        raise ValueError("the step response is empty; allowed: at least one sample")
    return best[1], best[2], best[3]


def identify(
    scenario: str = "paper_flat",
    steps=DEFAULT_STEPS,
    hold: float = 0.3,
    rest: float = 0.5,
    noise: str = "none",
    fit_window: float = 0.1,
    progress: bool = False,
) -> Identification:
    """Measure the normalized step responses of the module docstring on ``scenario``'s
    terrain and sole (bed by default). ``hold``: how long each step lasts (s); ``rest``:
    the time between steps (s)."""
    from cosim.scenario import load_scenario
    from cosim.sensors_sim import make_noise
    from cosim.simulation import Simulation
    from walking_control.controller import Controller
    from walking_control.robot_model import half_sitting_joints
    from walking_control.wpg import FootstepPlan

    sc = load_scenario(scenario)
    sole = sc.build_sole_model()
    dsp = [s for s in steps if s[0] == "dsp"]
    ssp = [s for s in steps if s[0] == "ssp"]
    t_dsp0 = 2.0  # after the start-up blend
    t_ssp_len = len(ssp) * (hold + rest) + 1.0
    plan = FootstepPlan.from_steps(
        1, 0.0, ssp=max(t_ssp_len, 1.0), dsp=2.0, initial_hold=t_dsp0 + len(dsp) * (hold + rest), final_hold=0.2
    )
    schedule = []
    t = t_dsp0
    for s in dsp:
        schedule.append((t, s))
        t += hold + rest
    t_ssp0 = plan.initial_hold + plan.initial_dsp + 0.6  # the swing foot is up by then
    t = t_ssp0
    for s in ssp:
        schedule.append((t, s))
        t += hold + rest
    t_end = t + 0.1

    sim = Simulation(
        sole=sc.sole,
        terrain=sc.build_terrain(),
        sole_model=sole,
        noise=make_noise(noise),
        seed=0,
        servo_gains=sc.build_servo_gains(),
    )
    ctrl = Controller(plan, sole, "closed_loop", _fixed_timing_config())
    sim.reset(half_sitting_joints())
    clock = [0.0]

    def offsets(*_a, **_k):
        o = [np.zeros(6), np.zeros(6)]
        for t0, (_ph, foot, comp, size, _row) in schedule:
            if t0 - 1e-9 <= clock[0] < t0 + hold - 1e-9:
                o[foot][comp] += size
        return o[0], o[1]

    _step_feet(ctrl, offsets)  # the loop under test is opened here
    dt = sc.control_period
    from tqdm import tqdm

    for _ in tqdm(range(int(math.ceil(t_end / dt))), disable=not progress, leave=False, desc="identify"):
        s = sim.read_sensors()
        clock[0] = float(s.t)
        q = ctrl.step(s, s.t)
        sim.advance(np.asarray(q, float), dt)
    sim.close()
    log = ctrl.log
    J = np.asarray(sole.J, dtype=float)
    n_fit = int(round(fit_window / dt))
    out = Identification(dt=dt)
    for t0, (phase, foot, comp, size, row) in schedule:
        side = ("right", "left")[foot]
        mu = log[f"mu_meas_{side}"]
        k0 = int(round(t0 / dt))
        base = mu[k0 - 20 : k0, row].mean()
        model = J[row, comp] * size
        resp = (mu[k0 + 1 : k0 + 1 + n_fit, row] - base) / model
        r, d, tau = fit_fopdt(resp, dt)
        out.steps.append(
            {
                "phase": phase,
                "foot": side,
                "row": ROWS[row],
                "fz": float(mu[k0 - 20 : k0, 2].mean()),
                "response": resp,
                "r": r,
                "delay_ticks": d,
                "lag_s": tau,
                "peak": float(np.max(resp)) if r > 0 else float(np.min(resp)),
            }
        )
    return out


def _fixed_timing_config():
    """The default controller on the plan's clock (no replanning: the steps must come at
    known times) and without the T_p estimate."""
    import dataclasses

    from walking_control.config import ControllerConfig

    cfg = ControllerConfig()
    cfg.wpg = dataclasses.replace(cfg.wpg, online=False)
    return cfg


def _step_feet(ctrl, offsets) -> None:
    """Route the controller's admittance to ``offsets``: its both-feet tick
    (``AdmittanceController.tick``, what ``Controller.step`` calls) and the per-foot calls."""
    clock_feet = {"right": 0, "left": 1}

    def tick(*_a, **_k):
        return offsets()

    ctrl.admittance.tick = tick

    for name, foot in (("right", ctrl.admittance.right), ("left", ctrl.admittance.left)):
        i = clock_feet[name]

        def update(*_a, _i=i, **_k):
            return offsets()[_i]

        foot.update = update
        foot.hold = update


def margins(ident: Identification, lambda_a: float) -> list:
    """Per identified step: spectral radius of the sampled loop with pole λ_a (1/s) on the
    fitted plant, and the gain margin (critical gain / λ_a dt; inf if stable at any gain,
    negative static ratios excluded: that row is not a stiffness the loop can invert)."""
    from walking_control.admittance_margins import cop_loop_radius, critical_gain

    g = -float(lambda_a) * ident.dt
    rows = []
    for s in ident.steps:
        r, d, tau = s["r"], s["delay_ticks"], s["lag_s"]
        if r <= 0:
            rows.append({**_key(s), "radius": float("nan"), "gain_margin": float("nan")})
            continue
        g_c = critical_gain(r, d, tau, ident.dt)
        rows.append({**_key(s), "radius": cop_loop_radius(g, r, d, tau, ident.dt), "gain_margin": g_c / g})
    return rows


def _key(s: dict) -> dict:
    return {k: s[k] for k in ("phase", "foot", "row", "fz", "r", "delay_ticks", "lag_s")}
