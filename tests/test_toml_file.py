"""A TOML input file: its table, or a one-line error naming it."""

import pytest

from sole_fem.errors import InputError
from sole_fem.toml_file import read_toml


def test_read_toml(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text('name = "x"\n[run]\nsettle_time = 1.5\n')
    assert read_toml(p) == {"name": "x", "run": {"settle_time": 1.5}}
    p.write_text("name = \n")
    with pytest.raises(ValueError, match=r"a.toml: not valid TOML"):
        read_toml(p)
    p.write_bytes(b'name = "\xff"\n')
    with pytest.raises((ValueError, InputError), match=r"a.toml"):
        read_toml(p)
    with pytest.raises(InputError, match=r"cannot be read as a TOML text file"):
        read_toml(tmp_path)  # a folder
    with pytest.raises(InputError, match=r"nope.toml: cannot be read as a TOML text file \(No such file"):
        read_toml(tmp_path / "nope.toml")
    with pytest.raises(InputError, match=r"^robot table not found: .*nope.toml$"):
        read_toml(tmp_path / "nope.toml", what="robot table")
