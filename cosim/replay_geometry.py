"""The geometry of a replay (``cosim.replay``): the robot's body poses by forward
kinematics of the logged configuration, the soles' points and their compression, the
support polygon, and the terrain as the page draws it."""

from __future__ import annotations

import numpy as np

from cosim.metrics import convex_hull
from cosim.replay_page import pack
from sole_fem.gait import SIDES as FEET

__all__ = [
    "SOLE_FRAMES",
    "body_poses",
    "body_side",
    "sole_points",
    "compression",
    "terrain_top",
    "support",
    "terrain_scene",
    "ground_object",
    "quat_xyzw",
    "rot_from_quat",
]

SOLE_FRAMES = ("r_sole", "l_sole")


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of the rotation ``R``."""
    import pinocchio as pin

    return np.asarray(pin.Quaternion(np.asarray(R, float)).coeffs())  # x, y, z, w


def body_poses(log: dict, idx: np.ndarray, table=None):
    """World poses of every body frame and both sole frames at the ticks ``idx``, by
    Pinocchio's forward kinematics of the logged configuration. Returns
    ``(names, pos (F, B, 3), quat (F, B, 4) as x, y, z, w, table)``."""
    import pinocchio as pin

    from walking_control.robot_model import build_pinocchio_model
    from walking_control.robot_table import load_robot_table

    table = table or load_robot_table()
    model = build_pinocchio_model(table)
    data = model.createData()
    names = [b.name for b in table.bodies] + list(SOLE_FRAMES)
    fids = [model.getFrameId(n) for n in names]
    pp = np.asarray(log["truth.pelvis_pos"], float)
    pR = np.asarray(log["truth.pelvis_R"], float)
    qj = np.asarray(log["truth.q"], float)
    if qj.shape[1] != model.nq - 7:
        raise ValueError(f"truth.q has {qj.shape[1]} joints; the robot model has {model.nq - 7}")
    pos = np.empty((len(idx), len(names), 3))
    quat = np.empty((len(idx), len(names), 4))
    q = np.zeros(model.nq)
    for i, k in enumerate(idx):
        q[0:3] = pp[k]
        q[3:7] = quat_xyzw(pR[k])
        q[7:] = qj[k]
        pin.framesForwardKinematics(model, data, q)
        for j, f in enumerate(fids):
            M = data.oMf[f]
            pos[i, j] = M.translation
            quat[i, j] = quat_xyzw(M.rotation)
    return names, pos, quat, table


def body_side(name: str) -> str:
    """ "right", "left" or "centre": the side of the robot a body is on (its name's prefix)."""
    return "right" if name.startswith("r_") else "left" if name.startswith("l_") else "centre"


def sole_points(kind: str, sole_model):
    from cosim.soles import build_sole

    if kind == "rigid":
        return build_sole("rigid"), "penetration of the rigid foot's contact points"
    if kind in ("ffrf", "modal"):
        return (
            build_sole("bed", sole_model=sole_model),
            "interference of the undeformed foam with the terrain (this log has no modal "
            "coordinates: the flexible sole's deformed surface is not logged)",
        )
    return build_sole("bed", sole_model=sole_model), "compression of the bed sole's points"


def compression(ground, sole, R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(F, N) penetration d = (h - p_z) n_z >= 0 of the sole points (the law of cosim.point_contact)."""
    pts = p[:, None, :] + np.einsum("fij,nj->fni", R, sole.p_normal)
    d = np.zeros(pts.shape[:-1])
    near = pts[..., 2] < terrain_top(ground)  # points above the highest terrain touch nothing
    if near.any():
        x, y, z = pts[..., 0][near], pts[..., 1][near], pts[..., 2][near]
        dn = np.maximum(0.0, ground.height(x, y) - z)
        hit = dn > 0  # the normal only where a point touches (its gradient costs 4 heights)
        if hit.any():
            dn[hit] *= ground.normal(x[hit], y[hit])[..., 2]
        d[near] = dn
    return d


def terrain_top(ground) -> float:
    """An upper bound of the terrain height (m)."""
    from sole_fem.ground import FlatGround, GravelGround, PlankToGravel

    if isinstance(ground, FlatGround):
        return float(ground.z)
    if isinstance(ground, GravelGround):
        return float(ground.z)
    if isinstance(ground, PlankToGravel):
        return max(float(ground.plank_top), float(ground.gravel.z))
    return np.inf


def support(log: dict, idx: np.ndarray, R: np.ndarray, p: np.ndarray, sole):
    """Per frame: number of hull vertices and the hull (F, 8, 3) of the footprints of
    the feet in contact (``truth.<foot>.n_contacts > 0``), at the contact surface."""
    L, W, H = sole.length, sole.width, sole.thickness
    corners = np.array([[sx * L / 2, sy * W / 2, -H] for sx in (-1, 1) for sy in (-1, 1)])
    count = np.zeros(len(idx), np.uint8)
    out = np.zeros((len(idx), 8, 3))  # unused slots repeat the first vertex (no NaN)
    for i, k in enumerate(idx):
        cw = [p[i, f] + corners @ R[i, f].T for f, foot in enumerate(FEET) if log[f"truth.{foot}.n_contacts"][k] > 0]
        if not cw:
            continue
        c = np.vstack(cw)
        hull = convex_hull(c[:, :2])
        z = float(c[:, 2].mean()) + 0.001
        count[i] = len(hull)
        out[i, :, :2] = hull[0]
        out[i, : len(hull), :2] = hull
        out[i, :, 2] = z
    return count, out


def terrain_scene(ground, xy_range) -> dict:
    """The terrain as the page draws it (plane, plank, stones) over ``xy_range`` plus a margin."""
    from sole_fem.ground import FlatGround, GravelGround, PlankToGravel

    (x0, x1), (y0, y1) = xy_range
    area = [x0 - 0.8, x1 + 0.8, y0 - 0.6, y1 + 0.6]

    def gravel(g: GravelGround) -> dict:
        return {
            "bed_z": float(g.bed_z),
            "extent": [float(v) for v in g.extent],
            "n_stones": g.n_stones,
            "centers": pack(g.centers),
            "semi_axes": pack(g.semi_axes),
            "yaw": pack(g.yaw),
        }

    if isinstance(ground, FlatGround):
        return {"kind": "flat", "z": float(ground.z), "area": area}
    if isinstance(ground, GravelGround):
        return {"kind": "gravel", "z": float(ground.bed_z), "area": area, "gravel": gravel(ground)}
    if isinstance(ground, PlankToGravel):
        ex = ground.extent
        return {
            "kind": "plank_to_gravel",
            "z": float(ground.gravel.bed_z),
            "area": area,
            "plank": {
                "x_start": float(ex[0]),
                "x_end": float(ground.x_end),
                "top": float(ground.plank_top),
                "y": [float(ex[2]), float(ex[3])],
            },
            "gravel": gravel(ground.gravel),
        }
    raise ValueError(
        f"terrain {type(ground).__name__} cannot be drawn; allowed: FlatGround, "
        "GravelGround, PlankToGravel (sole_fem.ground)"
    )


def ground_object(terrain):
    """The ``sole_fem.ground`` object behind ``terrain`` ("flat", a Ground or a
    ``cosim.terrain`` HeightField)."""
    from cosim.terrain import HeightField
    from sole_fem.ground import FlatGround

    if isinstance(terrain, str):
        if terrain != "flat":
            raise ValueError(f"terrain {terrain!r} is unknown; allowed: 'flat' or a sole_fem.ground object")
        return FlatGround()
    if isinstance(terrain, HeightField):
        g = terrain.ground
        if g is None and terrain.flat:
            return FlatGround(z=terrain.z0)
        if g is None:
            raise ValueError("terrain: this height field keeps no sole_fem.ground object to draw")
        return g
    return terrain


def rot_from_quat(x, y, z, w) -> np.ndarray:
    """The rotation matrix of the unit quaternion (x, y, z, w) (the inverse of
    ``quat_xyzw``)."""
    import pinocchio as pin

    return np.asarray(pin.Quaternion(np.array([x, y, z, w], float)).toRotationMatrix())
