"""Memory the machine has free, and a clear refusal of work that would not fit.

Standard library only. ``available_memory()`` reads ``MemAvailable`` (Linux
``/proc/meminfo``; elsewhere the free physical pages); ``check_memory(estimate, what,
hint)`` raises ``sole_fem.errors.InputError`` before any computation when an estimate
exceeds ``MEMORY_FRACTION`` of it, saying how much was estimated, how much is free,
and what to change.
"""

from __future__ import annotations

import os

from .errors import InputError

__all__ = ["available_memory", "check_memory", "format_bytes", "MEMORY_FRACTION"]

#: At most this fraction of the free memory may be planned for one job.
MEMORY_FRACTION = 0.8


def available_memory() -> int | None:
    """Bytes of memory available to a new job now (None if unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def format_bytes(n: float) -> str:
    """``1.5 GB``, ``320 MB``, ... (powers of 1024)."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1024 or unit == "TB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024.0
    return f"{n:.3g} TB"  # pragma: no cover


def check_memory(estimate: float, what: str, hint: str, available: int | None = None) -> None:
    """Raise ``InputError`` if ``estimate`` bytes exceed ``MEMORY_FRACTION`` of the free
    memory (``available``, default :func:`available_memory`; unknown: no check).

    ``what`` names the input (e.g. ``"--mesh 100 60 20"``), ``hint`` what to change."""
    free = available_memory() if available is None else available
    if free is None:
        return
    if estimate > MEMORY_FRACTION * free:
        raise InputError(
            f"{what} needs about {format_bytes(estimate)} of memory and "
            f"{format_bytes(free)} is free; allowed: at most "
            f"{format_bytes(MEMORY_FRACTION * free)} ({hint})"
        )
