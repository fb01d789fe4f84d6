"""Atomic file output: write a temporary file in the target's folder, ``fsync`` it, then
``os.replace`` it onto the target.

A reader never sees a half-written result, and a failed write leaves the previous file
(or nothing) in place. ``atomic_path`` yields the temporary name (for writers that
take a path), ``atomic_open`` an open file; ``write_text`` and ``save_figure`` use
them. The temporary file gets the mode an ordinary ``open`` would give (0o666 less the
umask, applied by the kernel; the umask is never changed). Standard library only, so
that every package — including ``walking_control``, which otherwise imports only
``sole_fem.model`` — can use it.

``check_output_dir`` / ``check_output_file`` say, before any computation, whether an
output path can be created and written (``sole_fem.errors.InputError`` if not).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

_TMP_TRIES = 100


def _create_temp(folder: Path, prefix: str, suffix: str) -> str:
    """Create a new empty file in ``folder`` and return its name. ``os.open`` with mode
    0o666 lets the kernel apply the process umask: the file gets the mode an ordinary
    ``open(path, "w")`` would give, and the umask itself is never read or changed (a
    read-and-restore of ``os.umask`` races with threads creating files meanwhile)."""
    for _ in range(_TMP_TRIES):
        name = folder / f"{prefix}{secrets.token_hex(6)}{suffix}"
        try:
            fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return str(name)
    raise FileExistsError(f"no free temporary name in {folder} after {_TMP_TRIES} tries")


def _fsync_file(path: str) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[str]:
    """Yield a temporary file name next to ``path``; on success it is flushed to disk
    (``fsync``) and replaces ``path``.

    The temporary name keeps ``path``'s suffix (or ``suffix``), so writers that pick a
    format from the extension (``savefig``, ``np.savez``, meshio) work unchanged. The
    parent folder is created; on an exception the temporary file is removed.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_temp(target.parent, f".{target.name}.", target.suffix if suffix is None else suffix)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path`` for writing (``mode`` "w" or "wb"; text is
    UTF-8 with untranslated newlines); on success it replaces ``path`` (``atomic_path``)."""
    with atomic_path(path, suffix=".tmp") as tmp:
        text: dict[str, Any] = {} if "b" in mode else {"newline": "", "encoding": "utf-8"}
        with open(tmp, mode, **text) as fh:
            yield fh


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike[str], close: bool = True, **savefig_kwargs: Any) -> Path:
    """``fig.savefig`` to ``path`` atomically; returns the path. ``close``: close the
    figure afterwards (pyplot's ``close``), also when saving fails."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, **savefig_kwargs)
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return Path(path)


def _unwritable(what: str, path: Path, exc: OSError) -> Exception:
    from .errors import InputError

    reason = exc.strerror or str(exc)
    return InputError(
        f"{what} {str(path)!r} cannot be created or written ({reason}); allowed: a path where you may write"
    )


def check_output_dir(path: str | os.PathLike[str] | None, what: str = "--out") -> Path:
    """Make sure the folder ``path`` exists (created if needed) and is writable, before
    any computation. Raises ``sole_fem.errors.InputError`` naming ``what`` otherwise
    (an empty path, an existing file, a folder that cannot be created or written)."""
    from .errors import InputError

    if path is None or not str(path).strip():
        raise InputError(f"{what} is empty; allowed: a folder path")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{what} {str(p)!r} is an existing file; allowed: a folder (new or existing)")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".softsole-write-check.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise _unwritable(what, p, exc) from None
    return p


def check_output_file(path: str | os.PathLike[str] | None, what: str = "--out") -> Path:
    """Make sure the file ``path`` can be written (its folder is created if needed),
    before any computation. Raises ``sole_fem.errors.InputError`` naming ``what``
    otherwise (an empty path, an existing folder, a folder that cannot be written)."""
    from .errors import InputError

    if path is None or not str(path).strip():
        raise InputError(f"{what} is empty; allowed: a file path")
    p = Path(path)
    if p.is_dir() or str(path).endswith(os.sep):
        raise InputError(f"{what} {str(p)!r} is a folder; allowed: a file path")
    check_output_dir(p.parent if str(p.parent) else ".", what=f"{what} folder")
    if p.exists() and not os.access(p, os.W_OK):
        raise InputError(f"{what} {str(p)!r} exists and is not writable")
    return p
