"""The k_f laws of a sole model (``sole_fem.model.SoleModel.kf``) as one scalar function,
``kf_of``, written once: ``SoleModel.kf`` calls it in plain Python and
``walking_control.admittance_kernels`` compiles the same function into the admittance's
tick. The laws are the paper's (docs/stabilizer.md) and the fitted ones of
``SoleModel.fitted``.
"""

from __future__ import annotations

import functools
import math

__all__ = ["KF_LAWS", "kf_of", "log_table"]


@functools.lru_cache(maxsize=32)
def log_table(xs: tuple, ys: tuple) -> tuple:
    """The logarithms of a loglog table's nodes (computed once per table)."""
    return [math.log(v) for v in xs], [math.log(v) for v in ys]


#: codes of the k_f laws of ``kf_of``: the paper's DSP and SSP laws, the fitted table
#: (linear in F_z), loglog table (linear in log k_f against log F_z) and power law
KF_LAWS = {"dsp": 0, "ssp": 1, "table": 2, "loglog_table": 3, "power": 4}


def kf_of(fz, law, p, xs, ys):
    """k_f at the normal force fz (N) for the law coded ``law`` (``KF_LAWS``), in scalar
    math (plain Python here; ``walking_control.admittance_kernels`` compiles this same
    function for the admittance's tick). p = [F_z0, kf_min, kf_max, kf_ssp, exponent,
    fitted kf_min, fitted kf_max]; xs, ys: a table's nodes (F_z/F_z0, k_f; their
    logarithms for a loglog table). With r = F_z/F_z0: "dsp" clip(r, kf_min, kf_max);
    "ssp" kf_ssp; "power" clip(max(r, 1e-12)^exponent, fitted kf_min, kf_max); the
    tables: ``numpy.interp`` (constant beyond the ends) of ys against xs at r, or at
    log max(r, 1e-300) and then exp."""
    if law == 1:
        return p[3]
    ratio = fz / p[0]
    if law == 0:
        return min(max(ratio, p[1]), p[2])
    if law == 4:
        return min(max(max(ratio, 1e-12) ** p[4], p[5]), p[6])
    loglog = law == 3
    x = math.log(max(ratio, 1e-300)) if loglog else ratio
    n = len(xs)
    if x <= xs[0]:
        y = ys[0]
    elif x >= xs[n - 1]:
        y = ys[n - 1]
    else:
        j = 0
        while xs[j + 1] <= x:
            j += 1
        slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
        y = slope * (x - xs[j]) + ys[j]
    return math.exp(y) if loglog else y
