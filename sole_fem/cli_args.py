"""Argument types shared by the ``softsole`` subcommands (``argparse`` ``type=``)."""

from __future__ import annotations

import argparse

__all__ = ["nonneg_int"]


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
