"""The robot parameter table: the mass split, and clear errors for a malformed table."""

import copy

import pytest

from walking_control import robot_table as rt

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib


@pytest.fixture(scope="module")
def table():
    return rt.load_robot_table()


def test_mass_split_matches_comparable_humanoids(table):
    def share(pred):
        return sum(b.mass for b in table.bodies if pred(b.name)) / table.total_mass

    leg = ("hip", "thigh", "shank", "ankle", "foot")
    assert share(lambda n: n == "pelvis") == pytest.approx(0.16, abs=0.01)
    assert share(lambda n: n in ("chest_pitch_link", "torso", "neck_yaw_link", "head")) == pytest.approx(0.24, abs=0.01)
    assert share(lambda n: n.startswith("r_") and any(k in n for k in leg)) == pytest.approx(0.17, abs=0.01)
    assert share(lambda n: n.startswith("l_") and not any(k in n for k in leg)) == pytest.approx(0.13, abs=0.01)


def _raw():
    with open(rt.DEFAULT_TABLE, "rb") as fh:
        return tomllib.load(fh)


def test_negative_mass_is_a_clear_error():
    data = _raw()
    data["chain"][1]["segment"][2]["mass"] = -2.6
    with pytest.raises(rt.RobotTableError, match=r"thigh.*'mass' must be a positive number"):
        rt.parse_robot_table(data)


def test_missing_segment_is_a_clear_error():
    data = _raw()
    data["chain"][2]["segment"] = [s for s in data["chain"][2]["segment"] if s["name"] != "head"]
    with pytest.raises(rt.RobotTableError, match=r"missing segments \['head'\]"):
        rt.parse_robot_table(data)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["chain"][1]["segment"][0].update(axis="w"), "'axis' must be"),
        (lambda d: d["chain"][1]["segment"][3]["limits"].update(lower=3.0), "lower < upper"),
        (lambda d: d["chain"][1]["segment"][0].update(parent="nowhere"), "not defined before"),
        (lambda d: d["foot"].update(length=0.0), "'length' must be a positive"),
        (lambda d: d["chain"][1]["segment"][1].update(box=[0.1, 0.1]), "'box' must be 3"),
        (lambda d: d.pop("sole"), r"missing section \[sole\]"),
    ],
)
def test_malformed_table_errors(edit, message):
    data = copy.deepcopy(_raw())
    edit(data)
    with pytest.raises(rt.RobotTableError, match=message):
        rt.parse_robot_table(data)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(rt.RobotTableError, match="robot table not found: .*nope.toml"):
        rt.load_robot_table(tmp_path / "nope.toml")
