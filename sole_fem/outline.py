"""A sole's outline from CAD: a closed polygon with optional holes, read from SVG, DXF
or CSV and checked before it is meshed.

Readers (one per file type, chosen by the suffix):

- ``.svg`` and ``.dxf``: trimesh's 2-D path loaders (``trimesh.load_path``; SVG through
  ``svg.path`` and ``lxml``). Lines, polylines, arcs, circles and Bézier/spline curves
  are sampled into polygons by trimesh. SVG's y axis points *down* the page; it is
  flipped (y ← −y), so a drawing of the sole seen from above, toe to the right, gives
  the sole frame's x forward and y to the left. DXF coordinates are used as they are.
- ``.csv``: one ``x, y`` pair per line; rings are separated by a blank line; lines
  starting with ``#`` and a header line (``x,y``) are skipped. Each ring must end on
  its first point (a closed ring, as in GIS files).

Coordinates are in the file's drawing units times ``units`` (``"m"``, ``"cm"``,
``"mm"`` — the default, CAD's usual unit — or ``"in"``). When a DXF file declares its
units (``$INSUNITS``) and they disagree with ``units``, that is an error rather than
a silent factor of 1000.

Checks (:meth:`Outline.from_rings`; each failure is a one-line ``ValueError`` naming the
file and the ring): every curve is closed; every ring has ≥ 3 distinct points, a
non-zero area and does not cross itself; the ring of largest area is the outline and
every other ring is a hole strictly inside it; holes do not overlap each other or touch
the outline (shapely's validity rules). Only one sole per file: a ring outside the
outline is an error, and so is an island inside a hole.

Normal form: coordinates rounded to 1 pm, the outline counter-clockwise, each hole
counter-clockwise too, every ring starting at its lowest-x (then lowest-y) vertex, holes
sorted by that vertex. So the same shape read from SVG, DXF or CSV is the same array, bit
for bit, and meshes to the same mesh.

Public API: :class:`Outline` (``shell``, ``holes``, ``area``, ``centroid``, ``bounds``,
``size``, ``translated``, ``to_dict``), :func:`read_outline`, :func:`write_outline_csv`,
:func:`write_outline_svg`, :data:`UNITS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import write_text

#: Length of one drawing unit, m.
UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "in": 0.0254}

#: trimesh's unit names (from DXF $INSUNITS) for the units above.
_TRIMESH_UNITS = {
    "m": ("meters", "m"),
    "cm": ("centimeters", "cm"),
    "mm": ("millimeters", "mm"),
    "in": ("inches", "in"),
}

#: Coordinates are rounded to this grid, m (1 pm: far below any CAD tolerance, far above
#: the round-off of a unit conversion).
ROUND_M = 1e-12


def _unit_scale(units: str) -> float:
    if units not in UNITS:
        raise ValueError(f"outline units {units!r} are unknown; allowed: {', '.join(UNITS)}")
    return UNITS[units]


def _normal_ring(ring: np.ndarray, ccw: bool = True) -> np.ndarray:
    """Rounded, without a repeated end point or repeated consecutive points, oriented,
    starting at the lowest (x, y) vertex."""
    r = np.round(np.asarray(ring, float) / ROUND_M) * ROUND_M
    r = r + 0.0  # no negative zeros
    if len(r) > 1 and np.all(r[0] == r[-1]):
        r = r[:-1]
    keep = np.ones(len(r), bool)
    keep[1:] = np.any(r[1:] != r[:-1], axis=1)
    r = r[keep]
    if len(r) > 1 and np.all(r[0] == r[-1]):
        r = r[:-1]
    if len(r) >= 3 and (_signed_area(r) > 0) != ccw:
        r = r[::-1]
    if len(r):
        start = np.lexsort((r[:, 1], r[:, 0]))[0]
        r = np.roll(r, -start, axis=0)
    return r


def _signed_area(r: np.ndarray) -> float:
    x, y = r[:, 0], r[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _fmt_pt(p, scale: float = 1.0) -> str:
    return f"({p[0] / scale:.6g}, {p[1] / scale:.6g})"


@dataclass(frozen=True)
class Outline:
    """A sole's footprint: ``shell`` (n, 2) counter-clockwise, m, and ``holes``
    (tuple of (m_i, 2) arrays, m), in normal form (module docstring). Build it with
    :meth:`from_rings` or :func:`read_outline`, which check it."""

    shell: np.ndarray
    holes: tuple = ()
    source: str = ""
    units: str = "m"
    meta: dict = field(default_factory=dict, compare=False)

    # ------------------------------------------------------------ building
    @classmethod
    def from_rings(
        cls, rings, where: str = "outline", units: str = "m", open_curves=(), shell_index: int | None = None
    ) -> Outline:
        """Check closed rings (each (n, 2), in ``units``) and sort them into the outline
        (ring ``shell_index``; default the ring of largest area) and its holes.
        ``open_curves``: curves of the source that do not close (each (n, 2)), reported
        as an error. ``where`` names the source in messages."""
        import shapely
        from shapely.geometry import LinearRing, Polygon
        from shapely.validation import explain_validity

        scale = _unit_scale(units)
        u = units
        if len(open_curves):
            c = np.asarray(open_curves[0], float)
            raise ValueError(
                f"{where}: {len(open_curves)} open curve(s), the first from {_fmt_pt(c[0])} to "
                f"{_fmt_pt(c[-1])} {u}; the outline and its holes must be closed curves"
            )
        rings = list(rings)
        if not rings:
            raise ValueError(f"{where}: no closed curve found; allowed: one closed outline with optional holes")
        normal = []
        for i, ring in enumerate(rings):
            try:
                r = np.asarray(ring, float)
            except (TypeError, ValueError):
                raise ValueError(f"{where}: ring {i} must be a list of (x, y) points") from None
            if r.ndim != 2 or r.shape[1] != 2:
                raise ValueError(f"{where}: ring {i} must be (n, 2) points (x, y), got shape {r.shape}")
            if not np.all(np.isfinite(r)):
                raise ValueError(f"{where}: ring {i} has non-finite coordinates")
            r = _normal_ring(r * scale)
            if len(r) < 3:
                raise ValueError(f"{where}: ring {i} has {len(r)} distinct point(s); a ring needs at least 3")
            ext = float(np.max(np.ptp(r, axis=0)))
            spread = np.linalg.svd(r - r.mean(axis=0), compute_uv=False)
            if spread[-1] <= 1e-9 * max(ext, 1e-300):
                raise ValueError(
                    f"{where}: ring {i} has zero area (its points are collinear); a sole outline must enclose an area"
                )
            if not LinearRing(r).is_simple:
                loc = _where_in(explain_validity(Polygon(r)), scale)
                raise ValueError(f"{where}: ring {i} crosses itself{loc}; allowed: simple closed curves")
            if abs(_signed_area(r)) <= 1e-9 * ext * ext:  # pragma: no cover - a simple ring has an area
                raise ValueError(f"{where}: ring {i} has zero area; a sole outline must enclose an area")
            normal.append(r)
        areas = [abs(_signed_area(r)) for r in normal]
        k = int(np.argmax(areas)) if shell_index is None else int(shell_index)
        shell = normal[k]
        shell_poly = Polygon(shell)
        holes = []
        for i, r in enumerate(normal):
            if i == k:
                continue
            if not shell_poly.contains(Polygon(r)):
                raise ValueError(
                    f"{where}: ring {i} is not inside the outline (ring {k}"
                    f"{', the largest' if shell_index is None else ''}); "
                    "allowed: holes strictly inside the sole's outline, one sole per file"
                )
            holes.append(_normal_ring(r, ccw=True))
        holes.sort(key=lambda h: (h[0, 0], h[0, 1]))
        poly = Polygon(shell, [h[::-1] for h in holes])
        if not poly.is_valid:
            why = explain_validity(poly)
            raise ValueError(
                f"{where}: the holes overlap each other, touch the outline or lie in "
                f"another hole ({_clean(why, scale)}); allowed: disjoint holes strictly "
                "inside the outline"
            )
        if shapely.area(poly) <= 0:  # pragma: no cover - caught above
            raise ValueError(f"{where}: the sole has zero area")
        return cls(shell=shell, holes=tuple(holes), source=where, units=units)

    # ---------------------------------------------------------- properties
    def polygon(self):
        """The shapely ``Polygon`` (holes as interiors)."""
        from shapely.geometry import Polygon

        return Polygon(self.shell, [h[::-1] for h in self.holes])

    @property
    def area(self) -> float:
        """Area of the sole (outline minus holes), m²."""
        return abs(_signed_area(self.shell)) - sum(abs(_signed_area(h)) for h in self.holes)

    @property
    def centroid(self) -> np.ndarray:
        """Area centroid (x, y) of the sole (holes removed), m."""
        c = self.polygon().centroid
        return np.array([c.x, c.y])

    @property
    def bounds(self) -> np.ndarray:
        """(x_min, y_min, x_max, y_max) of the outline, m."""
        return np.concatenate([self.shell.min(axis=0), self.shell.max(axis=0)])

    @property
    def size(self) -> tuple[float, float]:
        """(length along x, width along y) of the outline's bounding box, m."""
        b = self.bounds
        return float(b[2] - b[0]), float(b[3] - b[1])

    def translated(self, dx: float, dy: float) -> Outline:
        """The same outline moved by (dx, dy) m (normal form kept)."""
        d = np.array([dx, dy], float)
        return Outline(
            shell=_normal_ring(self.shell + d),
            holes=tuple(_normal_ring(h + d) for h in self.holes),
            source=self.source,
            units=self.units,
            meta=dict(self.meta),
        )

    def contains(self, point) -> bool:
        """Whether the point (x, y) (m) is inside the convex hull of the outline."""
        from shapely.geometry import Point

        return bool(self.polygon().convex_hull.contains(Point(float(point[0]), float(point[1]))))

    def to_dict(self) -> dict:
        """JSON-ready description (m): source, area, bounds, the rings."""
        return {
            "source": self.source,
            "file_units": self.units,
            "area_m2": self.area,
            "bounds_m": self.bounds.tolist(),
            "n_holes": len(self.holes),
            "shell": self.shell.tolist(),
            "holes": [h.tolist() for h in self.holes],
            **self.meta,
        }


def _where_in(why: str, scale: float) -> str:
    """' near (x, y) unit' from shapely's "Self-intersection[x y]" text."""
    import re

    m = re.search(r"\[([-+0-9.eE]+) ([-+0-9.eE]+)\]", why)
    if not m:
        return ""
    return f" near ({float(m.group(1)) / scale:.6g}, {float(m.group(2)) / scale:.6g}) in file units"


def _clean(why: str, scale: float) -> str:
    import re

    return re.sub(
        r"\[([-+0-9.eE]+) ([-+0-9.eE]+)\]",
        lambda m: f" near ({float(m.group(1)) / scale:.6g}, {float(m.group(2)) / scale:.6g}) in file units",
        why,
    ).replace("\n", " ")


# ---------------------------------------------------------------- readers
def read_outline(path, units: str = "mm") -> Outline:
    """The outline in the file ``path`` (``.svg``, ``.dxf`` or ``.csv``), coordinates in
    ``units`` (see module docstring), checked and in normal form (m)."""
    path = Path(path)
    _unit_scale(units)  # refuse unknown units before reading
    if not path.is_file():
        raise ValueError(f"outline file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    where = f"outline {path.name}"
    if suffix == ".csv":
        rings, open_curves = _read_csv(path, where)
    elif suffix in (".svg", ".dxf"):
        rings, open_curves = _read_path(path, where, units, flip_y=suffix == ".svg")
    else:
        raise ValueError(f"outline file {path.name!r}: unknown type {suffix!r}; allowed: .svg, .dxf, .csv")
    out = Outline.from_rings(rings, where=where, units=units, open_curves=open_curves)
    return Outline(shell=out.shell, holes=out.holes, source=str(path), units=units)


def _read_csv(path: Path, where: str):
    rings: list[np.ndarray] = []
    cur: list[tuple[float, float]] = []
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise ValueError(f"{where}: not a text file") from None
    lines = text.splitlines()
    header_seen = False
    for n, line in enumerate(lines + [""], start=1):
        s = line.strip()
        if s.startswith("#"):
            continue
        if not s:
            if cur:
                rings.append(np.array(cur))
                cur = []
            continue
        parts = [p for p in s.replace(";", ",").replace("\t", ",").split(",") if p.strip()]
        if len(parts) != 2:
            raise ValueError(f"{where}: line {n} has {len(parts)} values; allowed: two numbers x, y per line")
        try:
            cur.append((float(parts[0]), float(parts[1])))
        except ValueError:
            if not rings and not cur and not header_seen:
                header_seen = True  # a header such as "x,y"
                continue
            raise ValueError(f"{where}: line {n} ({s!r}) is not two numbers x, y") from None
    closed, open_ = [], []
    for r in rings:
        if len(r) >= 2 and np.all(r[0] == r[-1]):
            closed.append(r)
        else:
            open_.append(r)
    return closed, open_


def _read_path(path: Path, where: str, units: str, flip_y: bool):
    import trimesh

    try:
        p = trimesh.load_path(str(path))
    except Exception as exc:  # the loaders raise many types; one line names the file
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"{where}: cannot read it as {path.suffix[1:].upper()} ({msg})") from None
    if p is None or not hasattr(p, "entities") or len(p.entities) == 0:
        raise ValueError(f"{where}: no curves found; allowed: one closed outline with optional holes")
    declared = getattr(p, "units", None)
    if declared and declared.lower() not in _TRIMESH_UNITS[units]:
        raise ValueError(
            f"{where}: the file declares units {declared!r} but the outline units are "
            f"{units!r}; pass the file's units (allowed: {', '.join(UNITS)})"
        )
    if getattr(p, "vertices", np.zeros((0, 2))).shape[1] != 2:
        raise ValueError(f"{where}: the drawing is not planar (3-D curves); allowed: a 2-D outline")
    rings = [np.asarray(d, float) for d in p.discrete]
    open_curves = [np.asarray(p.entities[i].discrete(p.vertices), float) for i in p.dangling]
    if flip_y:
        rings = [r * np.array([1.0, -1.0]) for r in rings]
        open_curves = [c * np.array([1.0, -1.0]) for c in open_curves]
    return rings, open_curves


# ---------------------------------------------------------------- writers
def write_outline_csv(path, outline: Outline, units: str = "mm") -> Path:
    """Write ``outline`` as CSV (rings closed, separated by blank lines) in ``units``,
    atomically."""
    scale = _unit_scale(units)
    lines = [f"# sole outline, {units}; first ring the outline, then its holes", "x,y"]
    for i, r in enumerate((outline.shell, *outline.holes)):
        if i:
            lines.append("")
        closed = np.vstack([r, r[:1]]) / scale
        lines += [f"{x!r},{y!r}" for x, y in closed.tolist()]
    return write_text(path, "\n".join(lines) + "\n")


def write_outline_svg(path, outline: Outline, units: str = "mm") -> Path:
    """Write ``outline`` as one SVG path (y flipped to SVG's downward axis), in
    ``units`` per SVG user unit, atomically."""
    scale = _unit_scale(units)
    parts = []
    for r in (outline.shell, *outline.holes):
        pts = r / scale * np.array([1.0, -1.0])
        parts.append("M " + " L ".join(f"{x!r} {y!r}" for x, y in pts.tolist()) + " Z")
    b = outline.bounds / scale
    pad = 0.05 * max(b[2] - b[0], b[3] - b[1])
    vb = f"{b[0] - pad!r} {-b[3] - pad!r} {b[2] - b[0] + 2 * pad!r} {b[3] - b[1] + 2 * pad!r}"
    svg = (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{vb}">\n'
        f'  <path fill="none" stroke="black" d="{" ".join(parts)}"/>\n</svg>\n'
    )
    return write_text(path, svg)
