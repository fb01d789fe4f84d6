"""``softsole model``: print the HRP-4-class robot model's figures."""

from __future__ import annotations

import json


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "model",
        help="print the HRP-4-class robot model (mass, DoF, joints, COM, frames)",
        description="Build the Pinocchio model from data/robots/hrp4_class.toml and print its "
        "total mass, nq, nv, joint names, COM height in half-sitting, foot size, sole "
        "thickness and operational frames.",
    )
    p.add_argument("--table", default=None, help="robot parameter table (TOML); default: data/robots/hrp4_class.toml")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--write-urdf", metavar="FILE", default=None, help="also (re)write the URDF generated from the table to FILE"
    )
    p.set_defaults(func=_run)


def _run(args) -> int:
    from walking_control.robot_model import robot_summary
    from walking_control.robot_table import load_robot_table
    from walking_control.robot_urdf import write_urdf

    if args.write_urdf is not None:
        from sole_fem.atomic import check_output_file

        check_output_file(args.write_urdf, what="--write-urdf")
    table = load_robot_table(args.table)
    summary = robot_summary(table)
    if args.write_urdf:
        write_urdf(args.write_urdf, table)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(
        f"robot {summary['name']}: {summary['total_mass_kg']:.3f} kg, nq = {summary['nq']}, "
        f"nv = {summary['nv']} ({summary['n_actuated_joints']} actuated joints + free flyer)"
    )
    print(
        f"COM in half-sitting: {summary['com_height_half_sitting_m']:.4f} m above the soles "
        f"(x = {summary['com_half_sitting_m'][0]:+.4f} m)"
    )
    foot = summary["foot_size_m"]
    print(
        f"rigid foot {foot['length']} x {foot['width']} m, ankle {summary['ankle_height_m']} m "
        f"above the sole; foam sole {summary['sole_thickness_m']} m thick"
    )
    print("joints: " + ", ".join(summary["joint_names"]))
    print("frames (origin in parent body; world position in half-sitting):")
    for name, f in summary["frames"].items():
        print(f"  {name:11s} on {f['body']:8s} at {f['origin_in_body_m']}  world {f['half_sitting_world_m']}")
    return 0
