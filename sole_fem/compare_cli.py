"""``softsole compare --out DIR [--quick]``: nonlinear FEM vs the linear sole models."""
from __future__ import annotations


def _handler(args) -> int:
    from .compare import run_compare

    res = run_compare(args.out, quick=args.quick, gravel_seed=args.seed)
    print(f"wrote {args.out}/compare.json, compare.md and 4 PNGs")
    for q, d in res["errors"].items():
        print(f"  {q}: " + ", ".join(f"{k} rms {v['rms']:.3g}" for k, v in d.items()))
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="nonlinear sole FEM vs the linear / F_z-scaled / fitted models")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="coarse mesh and few points (tests)")
    p.add_argument("--seed", type=int, default=0, help="gravel seed")
    p.set_defaults(func=_handler)
