"""The default sole model (``data/soles/default.json``) and its generator.

``python -m sole_fem.presets [--out FILE]`` rebuilds the file.

K6 is the linear FEM's bonded plate stiffness; J(μ0) and δ0 come from the preloaded
neo-Hookean sole in unilateral contact with flat ground (``sole_fem.linearize``, the
``"contact_neo_hookean"`` method of :mod:`sole_fem.stiffness`), and the fitted F_z law
(``fz_law["fitted"]``, a table) from the same FEM at several F_z
(:func:`sole_fem.linearize.fit_fz_law`).  ``stiffness=`` may replace the computation by
any function with the signature of :func:`sole_fem.stiffness.compute_stiffness`.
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
    fit_law = kwargs.pop("fit_fz_law", True)
    result = stiffness(**kwargs)
    model = result.sole_model
    if fit_law and result.jacobian_method == "contact_neo_hookean":
        # the F_z law measured by the nonlinear contact FEM (sole_fem.linearize)
        from .contact import SoleContact
        from .linearize import fit_fz_law
        from .material import Material
        from .mesh import box_mesh

        material = Material.from_dict(model.meta["material"])
        divs = model.meta["mesh"]["divisions"]
        sc = SoleContact(box_mesh(model.length, model.width, model.thickness, *divs), material, model="neo_hookean")
        law, _ = fit_fz_law(sc, fz0=model.fz0)
        model.fz_law = {"paper": dict(model.fz_law["paper"]), "fitted": law}
        model.__post_init__()
    return model


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sole_fem.presets", description="Write the default sole model JSON."
    )
    parser.add_argument("--out", default=str(DEFAULT_JSON), help="output file (default: %(default)s)")
    args = parser.parse_args(argv)
    model = build_default_sole_model()
    model.to_json(args.out)
    print(
        f"wrote {args.out}: K6 diag = {[round(float(v), 3) for v in model.K6.diagonal()]}, "
        f"F_z0 = {model.fz0:.3f} N, delta0_z = {model.delta0[2] * 1e3:.3f} mm"
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

__all__ = ["build_default_sole_model", "DEFAULT_SIZE", "FZ0_DEFAULT"]
