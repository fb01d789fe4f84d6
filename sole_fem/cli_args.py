"""Argument types shared by the ``softsole`` subcommands (``argparse`` ``type=``)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["nonneg_int", "output_dir"]


def nonneg_int(what: str):
    """An ``argparse`` type: an integer >= 0; a bad value is a one-line usage error
    naming ``what`` (e.g. "seed", "workers")."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer >= 0, got {text!r}") from None
        if v < 0:
            raise argparse.ArgumentTypeError(f"{what} must be an integer >= 0, got {v}")
        return v

    parse.__name__ = what
    return parse


def output_dir(parser: argparse.ArgumentParser, path, what: str = "--out") -> Path:
    """The folder ``path`` created and checked writable (``sole_fem.atomic.check_output_dir``)
    before any work; an empty path, an existing file or a folder that cannot be written
    is a one-line usage error (``parser.error``, exit 2)."""
    from .atomic import check_output_dir
    from .errors import InputError

    try:
        return check_output_dir(path, what=what)
    except InputError as err:
        parser.error(str(err))
