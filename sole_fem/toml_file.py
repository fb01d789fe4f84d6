"""Reading a TOML input file with one-line errors that name it."""

from __future__ import annotations

import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the tomli backport (a declared dependency)
    import tomli as tomllib

from .errors import InputError

__all__ = ["read_toml", "shipped_names", "shipped_toml"]


def read_toml(path, what: str | None = None) -> dict:
    """The table of the TOML file ``path``. A file that is not valid TOML raises
    ``ValueError``, one that cannot be read as text ``InputError``; both name it.
    ``what`` (e.g. "controller configuration file"): a missing file is then the
    ``InputError`` "<what> not found: <path>"."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        if what is None:
            raise InputError(f"{path}: cannot be read as a TOML text file (No such file or directory)") from None
        raise InputError(f"{what} not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(
            f"{path}: cannot be read as a TOML text file ({getattr(exc, 'strerror', None) or exc})"
        ) from None


def shipped_names(folder: Path) -> list[str]:
    """Names (stems) of the TOML files shipped in ``folder``, sorted."""
    return sorted(p.stem for p in Path(folder).glob("*.toml"))


def shipped_toml(name: str, folder: Path, what: str) -> Path:
    """Path of the TOML input ``name``: a file given by path (``name`` ends in .toml, has
    a "/" or exists), or the ``what`` (e.g. "scenario") shipped in ``folder`` by that
    name. A missing file or unknown name raises ``ValueError`` (listing the shipped
    names), a folder ``InputError``."""
    p = Path(name)
    if p.suffix == ".toml" or p.exists() or "/" in name:
        if not p.exists():
            raise ValueError(f"{what} file {name!r} does not exist")
        if not p.is_file():
            raise InputError(f"{what} {name!r} is a folder; allowed: a shipped {what} name or a .toml file")
        return p
    p = Path(folder) / f"{name}.toml"
    if not p.exists():
        raise ValueError(
            f"{what} {name!r} is unknown; shipped {what}s: {', '.join(shipped_names(folder)) or '(none)'}"
            " (or give a path to a .toml file)"
        )
    return p
