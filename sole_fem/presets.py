"""The default sole model (``data/soles/default.json``) and its generator.

``python -m sole_fem.presets [--out FILE]`` rebuilds the file.

Today J(μ0) comes from the linear FEM's K6 by the chain rule (``SoleModel.from_K6``):
bonded bottom, no lift-off. The hook :func:`build_default_sole_model` is where the
contact-linearized J(μ0) and the fitted F_z law are plugged in (``sole_fem`` part 2):
pass ``stiffness=`` a function with the signature of
:func:`sole_fem.stiffness.compute_stiffness`.
"""
from __future__ import annotations

import argparse
import sys

from .model import DEFAULT_JSON, FZ0_DEFAULT, SoleModel
from .stiffness import DEFAULT_SIZE


def build_default_sole_model(stiffness=None, **kwargs) -> SoleModel:
    """Build the default :class:`SoleModel` (paper foam E = 0.32 MPa, ν = 0.31,
    0.224 × 0.13 × 0.02 m, F_z0 = 39 kg · g / 2, default mesh).

    ``stiffness``: callable like :func:`sole_fem.stiffness.compute_stiffness`
    (default that one); extra keyword arguments are passed to it.
    """
    if stiffness is None:
        from .stiffness import compute_stiffness as stiffness
    result = stiffness(**kwargs)
    return result.sole_model


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sole_fem.presets",
                                     description="Write the default sole model JSON.")
    parser.add_argument("--out", default=str(DEFAULT_JSON), help="output file (default: %(default)s)")
    args = parser.parse_args(argv)
    model = build_default_sole_model()
    model.to_json(args.out)
    print(f"wrote {args.out}: K6 diag = {[round(float(v), 3) for v in model.K6.diagonal()]}, "
          f"F_z0 = {model.fz0:.3f} N, delta0_z = {model.delta0[2] * 1e3:.3f} mm")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

__all__ = ["build_default_sole_model", "DEFAULT_SIZE", "FZ0_DEFAULT"]
