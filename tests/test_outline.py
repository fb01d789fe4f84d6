"""sole_fem.outline: reading SVG / DXF / CSV outlines, their checks and normal form."""

import numpy as np
import pytest

from sole_fem.outline import Outline, read_outline, write_outline_csv, write_outline_svg

# a right foot seen from above, toe at +x, with the instep (arch) on the medial (+y) side: non-convex
FOOT_MM = [
    (-112, -5),
    (-108, -25),
    (-95, -38),
    (-70, -42),
    (-30, -48),
    (20, -58),
    (60, -63),
    (90, -58),
    (108, -40),
    (112, -15),
    (110, 10),
    (100, 35),
    (80, 55),
    (55, 65),
    (30, 62),
    (5, 40),
    (-25, 25),
    (-60, 30),
    (-90, 33),
    (-105, 22),
]
HOLE_MM = [(-85, -15), (-55, -15), (-55, 5), (-85, 5)]


def _area(p):
    p = np.asarray(p, float)
    return 0.5 * abs(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def write_csv(path, rings, scale=1.0):
    lines = ["x,y"]
    for i, r in enumerate(rings):
        if i:
            lines.append("")
        lines += [f"{x * scale!r},{y * scale!r}" for x, y in list(r) + [r[0]]]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_svg(path, rings, closed=True):
    """One path per ring, y flipped (SVG's axis points down the page)."""
    paths = []
    for r in rings:
        d = "M " + " L ".join(f"{x} {-y}" for x, y in r) + (" Z" if closed else "")
        paths.append(f'<path d="{d}" fill="none" stroke="black"/>')
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" viewBox="-150 -100 300 200">\n' + "\n".join(paths) + "\n</svg>\n"
    )
    return path


def write_dxf(path, rings, closed=True, insunits=4):
    import ezdxf

    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = insunits
    msp = doc.modelspace()
    for r in rings:
        msp.add_lwpolyline(r, close=closed)
    doc.saveas(path)
    return path


def test_the_three_formats_give_the_same_outline_bit_for_bit(tmp_path):
    # CSV in metres (with a start point and direction of its own), SVG and DXF in mm
    rev = FOOT_MM[7:][::-1] + FOOT_MM[:7][::-1]
    csv = write_csv(tmp_path / "foot.csv", [rev, HOLE_MM], scale=1e-3)
    a = read_outline(csv, units="m")
    b = read_outline(write_svg(tmp_path / "foot.svg", [FOOT_MM, HOLE_MM]), units="mm")
    c = read_outline(write_dxf(tmp_path / "foot.dxf", [FOOT_MM, HOLE_MM[::-1]]), units="mm")
    for o in (b, c):
        assert np.array_equal(o.shell, a.shell) and len(o.holes) == 1
        assert np.array_equal(o.holes[0], a.holes[0])
    assert a.area == pytest.approx((_area(FOOT_MM) - _area(HOLE_MM)) * 1e-6, rel=1e-12)
    # the SVG's y flip keeps the sole's handedness: the instep vertex is on the +y side
    assert np.any(np.all(np.isclose(b.shell, [-0.025, 0.025], atol=1e-12), axis=1))
    assert a.size == pytest.approx((0.224, 0.128))


def test_normal_form_orientation_and_start():
    o = Outline.from_rings([np.array(FOOT_MM[::-1]) * 1e-3])
    x, y = o.shell[:, 0], o.shell[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    assert tuple(o.shell[0]) == (-0.112, -0.005)  # lowest x first
    assert not o.contains((0.2, 0.0)) and o.contains((0.0, 0.0))


def test_writers_round_trip(tmp_path):
    o = Outline.from_rings([np.array(FOOT_MM) * 1e-3, np.array(HOLE_MM) * 1e-3])
    for path in (write_outline_csv(tmp_path / "o.csv", o), write_outline_svg(tmp_path / "o.svg", o)):
        back = read_outline(path, units="mm")
        np.testing.assert_allclose(back.shell, o.shell, atol=1e-12)
        np.testing.assert_allclose(back.holes[0], o.holes[0], atol=1e-12)


def test_arcs_are_sampled_into_the_polygon(tmp_path):
    # a 200 x 100 mm rectangle with a semicircular toe of radius 50 mm, drawn with a bulge
    import ezdxf

    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4
    doc.modelspace().add_lwpolyline(
        [(0, 0, 0, 0, 0), (150, 0, 0, 0, 1), (150, 100, 0, 0, 0), (0, 100, 0, 0, 0)], format="xyseb", close=True
    )
    doc.saveas(tmp_path / "toe.dxf")
    o = read_outline(tmp_path / "toe.dxf")
    assert o.size == pytest.approx((0.2, 0.1), rel=1e-3)  # the arc is sampled (chords)
    assert o.area == pytest.approx(0.15 * 0.1 + np.pi * 0.05**2 / 2, rel=2e-3)


@pytest.mark.parametrize(
    "kind", ["open", "self_intersecting", "zero_area", "hole_outside", "overlapping_holes", "two_soles_in_file"]
)
@pytest.mark.parametrize("fmt", ["csv", "svg", "dxf"])
def test_bad_outlines_are_one_line_errors(tmp_path, kind, fmt):
    square = [(0, 0), (100, 0), (100, 50), (0, 50)]
    rings, closed = {
        "open": ([square], False),
        "self_intersecting": ([[(0, 0), (100, 50), (100, 0), (0, 50)]], True),
        "zero_area": ([[(0, 0), (50, 0), (100, 0)]], True),
        "hole_outside": ([square, [(150, 10), (160, 10), (160, 20), (150, 20)]], True),
        "overlapping_holes": (
            [square, [(10, 10), (40, 10), (40, 40), (10, 40)], [(30, 20), (60, 20), (60, 30), (30, 30)]],
            True,
        ),
        "two_soles_in_file": ([square, [(200, 0), (300, 0), (300, 50), (200, 50)]], True),
    }[kind]
    words = {
        "open": "open",
        "self_intersecting": "crosses itself",
        "zero_area": "zero area",
        "hole_outside": "not inside",
        "overlapping_holes": "overlap",
        "two_soles_in_file": "not inside",
    }[kind]
    path = tmp_path / f"bad.{fmt}"
    if fmt == "csv":
        if closed:
            write_csv(path, rings)
        else:
            path.write_text("\n".join(f"{x},{y}" for x, y in square) + "\n")
    elif fmt == "svg":
        write_svg(path, rings, closed)
    else:
        write_dxf(path, rings, closed)
    with pytest.raises(ValueError) as exc:
        read_outline(path)
    msg = str(exc.value)
    assert "\n" not in msg and path.name in msg, msg
    if fmt != "svg" or kind != "zero_area":
        assert words in msg, msg
    else:  # trimesh's SVG loader drops a degenerate path: nothing closed is left
        assert "zero area" in msg or "no c" in msg, msg


def test_other_bad_inputs(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_outline(tmp_path / "none.svg")
    (tmp_path / "a.step").write_text("x")
    with pytest.raises(ValueError, match="allowed: .svg, .dxf, .csv"):
        read_outline(tmp_path / "a.step")
    (tmp_path / "b.csv").write_text("0,0\n1,0,3\n")
    with pytest.raises(ValueError, match="line 2 has 3 values"):
        read_outline(tmp_path / "b.csv")
    with pytest.raises(ValueError, match="units 'millimeters'"):
        read_outline(write_dxf(tmp_path / "mm.dxf", [FOOT_MM]), units="in")
    with pytest.raises(ValueError, match="units 'km' are unknown"):
        read_outline(tmp_path / "b.csv", units="km")
    (tmp_path / "c.svg").write_text("<svg")
    with pytest.raises(ValueError, match="c.svg"):
        read_outline(tmp_path / "c.svg")
