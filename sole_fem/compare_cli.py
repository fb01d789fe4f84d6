"""``softsole compare --out DIR [--quick]``: nonlinear FEM vs the linear sole models.

``--out`` is checked (a folder that can be created and written) before any
computation. ``--quick`` (coarse 8 x 5 x 2 mesh, few load and CoP points; for tests)
says so in its output, in ``compare.json`` (``"quick": true``) and in ``compare.md``:
its numbers are not the converged ones of the README.
"""

from __future__ import annotations

from .cli_args import nonneg_int

QUICK_NOTE = (
    "quick run: coarse 8 x 5 x 2 mesh and few points, for tests; not the converged "
    "numbers (run without --quick for those)"
)


_seed = nonneg_int("seed")


def _handler(args) -> int:
    from .atomic import check_output_dir
    from .compare import run_compare

    check_output_dir(args.out, what="--out")
    if args.quick:
        print(f"softsole compare: {QUICK_NOTE}", flush=True)
    res = run_compare(args.out, quick=args.quick, gravel_seed=args.seed)
    print(f"wrote {args.out}/compare.json, compare.md and 4 PNGs" + (" (quick run)" if args.quick else ""))
    for q, d in res["errors"].items():
        print(f"  {q}: " + ", ".join(f"{k} rms {v['rms']:.3g}" for k, v in d.items()))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="nonlinear sole FEM vs the linear / F_z-scaled / fitted models")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="coarse mesh and few points (tests; not converged)")
    p.add_argument("--seed", type=_seed, default=0, help="gravel seed (integer >= 0)")
    p.set_defaults(func=_handler)
