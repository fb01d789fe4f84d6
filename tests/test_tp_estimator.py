"""Online T_p estimate: exact on a sampled first-order lag, robust to the samples it must
skip, and within 10 % in 2 s of walking on the kinematic plant with a known ZMP lag."""

import math

import numpy as np
import pytest

from sole_fem.model import SoleModel
from walking_control.controller import Controller
from walking_control.kinematic_plant import KinematicPlant
from walking_control.tp_estimator import TpEstimator, TpEstimatorConfig
from walking_control.wpg import FootstepPlan

DT = 0.005


def _lag(u, tp, y0):
    a = math.exp(-DT / tp)
    y = [np.array(y0, float)]
    for k in range(len(u) - 1):
        y.append(a * y[-1] + (1 - a) * u[k])
    return np.array(y)


def test_exact_on_a_sampled_first_order_lag():
    t = np.arange(600) * DT
    u = np.stack([0.03 * np.sin(2.0 * t), 0.05 * np.sign(np.sin(0.7 * t))], axis=1)
    y = _lag(u, 0.2, (0.0, 0.0))
    est = TpEstimator(TpEstimatorConfig(max_command_step=1.0), tp0=0.11, dt=DT)
    for k in range(len(t)):
        tp = est.update(u[k], y[k], True)
    assert tp == pytest.approx(0.2, rel=1e-3)  # the vague prior and the forgetting: 0.1 %
    assert est.samples > 100


def test_prior_until_enough_samples_and_skips_what_it_must():
    est = TpEstimator(TpEstimatorConfig(min_samples=50), tp0=0.11, dt=DT)
    assert est.tp == 0.11
    est.update((0.0, 0.0), (0.0, 0.0), True)
    est.update((0.0, 0.0), (1e-5, 0.0), True)  # below the excitation threshold
    est.update((0.1, 0.0), (0.0, 0.0), True)  # a command jump (support switch)
    est.update((0.1, 0.0), (float("nan"), 0.0), True)
    est.update((0.1, 0.0), (0.05, 0.0), False)  # no foot in contact
    assert est.samples == 0 and est.tp == 0.11
    with pytest.raises(ValueError, match="tp_min"):
        TpEstimatorConfig(tp_min=0.5, tp_max=0.2)
    with pytest.raises(ValueError, match="memory"):
        TpEstimatorConfig(memory=0.0)


@pytest.mark.parametrize("tp_true", [0.2, 0.06])
def test_converges_within_10_percent_in_2_s_of_walking_on_a_known_lag(tp_true):
    sole = SoleModel.default()
    plan = FootstepPlan.paper()
    c = Controller(plan, sole, "closed_loop")
    plant = KinematicPlant(c.model, sole, zmp_lag=tp_true, settle_time=0.0)
    t_walk = plan.initial_hold  # the ZMP starts to move: the first weight transfer
    u = None
    k = 0
    while k * c.dt <= t_walk + 2.0 + 1e-9:
        t = k * c.dt
        c.step(plant.sensors(c.q_command, t, zmp_command=u), t)
        u = c.zmp_command
        k += 1
    tp = c.log["tp_est"]
    assert abs(tp[-1] - tp_true) < 0.1 * tp_true
    assert tp[0] == pytest.approx(c.config.zmp_com.tp)  # it started from the prior
