"""Run folders: a folder that states what it holds, and stops cleanly on a signal.

Every command that writes a folder of results (``softsole walk``, ``demo``,
``ablation``, ``compare-soles``, and ``cosim.loop.run_scenario(out_dir=...)``)
opens it with :meth:`RunFolder.create` **before any computation**. That checks the
folder can be created and written, refuses a folder that holds another run (unless
``overwrite``), and writes the manifest ``run.json`` first::

    {"softsole_run": 1, "kind": "walk", "status": "running",
     "started": "2025-01-01T12:00:00+00:00", "finished": null,
     "command": ["softsole", "walk", ...], "pid": 1234, "version": "0.1.0",
     "inputs": {...}, "preexisting": [...], "subdirs": [...], "children": [...],
     "files": [...], "error": ""}

``status`` is one of :data:`STATUSES`:

- ``running``: the run has not finished. Found on disk with no process behind it,
  the run died without a word (killed, power loss): the folder is incomplete.
- ``complete``: the run did all it meant to (a walk that fell is complete: whether
  it succeeded is in its ``summary.json``).
- ``interrupted``: stopped by SIGINT / SIGTERM; what it wrote covers the run up to
  that instant.
- ``error``: stopped by a solver or internal failure (``error`` says which).

Readers (``compare-soles --runs``, campaigns) call :func:`require_complete`.

A folder whose run is still running (its ``pid`` alive on this machine) is refused
even with ``overwrite``. A rerun into a folder that holds a run refuses unless ``overwrite``, which first
removes the old run's files: every file that appeared in the folder after the old
run started (whatever wrote it — a replay page, a campaign row, a temporary file of
an interrupted write), the subfolders it registered (:meth:`RunFolder.subdir`) and
its child runs (:meth:`RunFolder.child`, or any run folder the same process
creates directly inside it while it is open, e.g. an ablation's walks). Files that were
in the folder before the old run started (``preexisting``) and unregistered
subfolders are kept. A folder written by an older softsole (a ``summary.json`` or
``log.npz`` without ``run.json``) counts as a run too; ``overwrite`` removes its
logs, summary, PNGs, ``vtk/`` and temporary files.

A run stopped by SIGINT / SIGTERM (``cosim.stop_signals.StopSignals``, re-exported
here) marks its folder ``interrupted``.

Public API: ``RunFolder``, ``read_manifest``, ``require_complete``,
``close_open_folders``, ``StopSignals``, ``MANIFEST``, ``STATUSES``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import shutil
import sys
from pathlib import Path

from cosim.stop_signals import StopSignals
from sole_fem.atomic import check_output_dir, write_text
from sole_fem.errors import InputError

__all__ = [
    "RunFolder",
    "read_manifest",
    "require_complete",
    "close_open_folders",
    "StopSignals",
    "MANIFEST",
    "STATUSES",
    "FORMAT",
]

MANIFEST = "run.json"
FORMAT = 1
STATUSES = ("running", "complete", "interrupted", "error")
#: What a folder written before run.json existed holds (removed by ``overwrite``).
_LEGACY_FILES = ("log.npz", "log.csv", "summary.json")
_LEGACY_DIRS = ("vtk",)

_OPEN: list[RunFolder] = []  # folders this process created and has not finished
#: The command line recorded in new manifests (``cosim.cli.main`` sets it; default sys.argv).
COMMAND: list[str] | None = None


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("softsole")
    except Exception:  # not installed (a source checkout on sys.path)
        return "unknown"


def read_manifest(path) -> dict | None:
    """The ``run.json`` of the folder ``path`` (None if there is none).

    Raises ``InputError`` if it exists but is not a softsole run manifest."""
    f = Path(path) / MANIFEST
    if not f.is_file():
        return None
    try:
        data = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{f} is not a readable softsole run manifest: {exc}") from None
    if not isinstance(data, dict) or "softsole_run" not in data or data.get("status") not in STATUSES:
        raise InputError(f"{f} is not a softsole run manifest (no softsole_run / status)")
    return data


def _alive(pid) -> bool:
    """Whether a process ``pid`` (another than this one) runs on this machine."""
    if not isinstance(pid, int) or pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _legacy_run(path: Path) -> bool:
    return any((path / n).is_file() for n in ("summary.json", "log.npz"))


def _describe(path: Path, manifest: dict | None) -> str:
    if manifest is None:
        return "a run written by an older softsole (no run.json)"
    return (
        f"a {manifest.get('kind', '?')} run (status {manifest.get('status')}, started {manifest.get('started', '?')})"
    )


def _remove(p: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


def _inside(folder: Path, name: str) -> Path | None:
    """``folder / name`` if it stays inside ``folder`` (manifest names are relative)."""
    p = folder / name
    try:
        p.resolve().relative_to(folder.resolve())
    except ValueError:
        return None
    return p if p.resolve() != folder.resolve() else None


def _clear(path: Path, manifest: dict | None) -> None:
    """Remove the run held in ``path`` (see the module docstring)."""
    if manifest is None:  # written by an older softsole
        summary = path / "summary.json"
        names = list(_LEGACY_FILES)
        with contextlib.suppress(OSError, ValueError):
            names += [Path(f).name for f in json.loads(summary.read_text()).get("files", [])]
        for n in names + list(_LEGACY_DIRS):
            _remove(path / n)
        for p in path.iterdir():
            if p.is_file() and (p.suffix == ".png" or (p.name.startswith(".") and p.name.endswith(".tmp"))):
                _remove(p)
        return
    for child in manifest.get("children", []):
        c = _inside(path, child)
        if c is not None and c.is_dir():
            _clear(c, read_manifest(c) if (c / MANIFEST).is_file() else None)
            with contextlib.suppress(OSError):
                c.rmdir()  # kept if something else lives there
    for d in manifest.get("subdirs", []):
        sub = _inside(path, d)
        if sub is not None:
            _remove(sub)
    keep = set(manifest.get("preexisting", []))
    for p in path.iterdir():
        if p.name not in keep and (p.is_file() or p.is_symlink()):
            _remove(p)
    for n in manifest.get("files", []):
        f = _inside(path, n)
        if f is not None and f.name not in keep and not f.is_dir():
            _remove(f)


class RunFolder:
    """One run's output folder and its manifest (see the module docstring).

    Create with :meth:`create`; ``path`` is the folder, ``manifest`` the dict
    written to ``run.json``. ``file(name)`` gives the path of an output inside it,
    ``subdir(name)`` registers and creates a subfolder, ``child(name, kind)`` opens
    a child run folder, ``finish(status)`` records how the run ended.
    """

    def __init__(self, path: Path, manifest: dict):
        self.path = Path(path)
        self.manifest = manifest

    # ----------------------------------------------------------------- opening
    @classmethod
    def check(cls, path, overwrite: bool = False, what: str = "--out") -> Path:
        """Raise ``InputError`` (naming ``what``) unless :meth:`create` would accept
        ``path``: a folder that can be created and written, holding no other run
        (or ``overwrite``). Creates the folder if needed, writes nothing in it."""
        if path is None or not str(path).strip():
            raise InputError(f"{what} is empty; allowed: a folder path")
        p = Path(path)
        if p.is_dir():
            old = read_manifest(p)
            if old is not None and old["status"] == "running" and _alive(old.get("pid")):
                raise InputError(
                    f"{what} {str(p)!r} is in use: a {old.get('kind', '?')} run started "
                    f"{old.get('started', '?')} is still running (pid {old.get('pid')}); allowed: "
                    "another folder (--overwrite does not remove a live run)"
                )
            if (old is not None or _legacy_run(p)) and not overwrite:
                raise InputError(
                    f"{what} {str(p)!r} holds {_describe(p, old)}; allowed: a new or empty folder, "
                    "or --overwrite to replace that run (its files are removed first)"
                )
        return check_output_dir(p, what=what)

    @classmethod
    def create(
        cls, path, kind: str, overwrite: bool = False, inputs: dict | None = None, command=None, what: str = "--out"
    ) -> RunFolder:
        """Check, clear (with ``overwrite``) and open ``path`` for a new run of ``kind``.

        Raises ``InputError`` (naming ``what``, the option that gave the folder) if it
        cannot be created or written, or if it holds another run and not ``overwrite``.
        """
        if not isinstance(kind, str) or not kind:
            raise InputError(f"run kind must be a non-empty string, got {kind!r}")
        p = cls.check(path, overwrite=overwrite, what=what)
        if overwrite:
            old = read_manifest(p)
            if old is not None or _legacy_run(p):
                _clear(p, old)
        manifest = {
            "softsole_run": FORMAT,
            "kind": kind,
            "status": "running",
            "started": _now(),
            "finished": None,
            "command": list(command if command is not None else (COMMAND or sys.argv)),
            "pid": os.getpid(),
            "version": _version(),
            "inputs": dict(inputs or {}),
            "preexisting": sorted(e.name for e in p.iterdir()),
            "subdirs": [],
            "children": [],
            "files": [],
            "error": "",
        }
        folder = cls(p, manifest)
        for parent in _OPEN:  # a run inside an open run of this process is its child
            if parent.path.resolve() == p.resolve().parent:
                parent._add_child(p.name)
        folder._write()
        _OPEN.append(folder)
        return folder

    # ------------------------------------------------------------------ contents
    def _write(self) -> None:
        write_text(self.path / MANIFEST, json.dumps(self.manifest, indent=2, default=str) + "\n")

    @property
    def status(self) -> str:
        return self.manifest["status"]

    def file(self, name: str) -> Path:
        """The path of the output ``name`` (relative to the folder)."""
        p = _inside(self.path, name)
        if p is None:
            raise InputError(f"run output {name!r} must lie inside the run folder {str(self.path)!r}")
        return p

    def subdir(self, name: str) -> Path:
        """Create the subfolder ``name`` and register it (``overwrite`` removes it)."""
        p = self.file(name)
        if name not in self.manifest["subdirs"]:
            self.manifest["subdirs"].append(name)
            self._write()
        p.mkdir(parents=True, exist_ok=True)
        return p

    def _add_child(self, name: str) -> None:
        if name not in self.manifest["children"]:
            self.manifest["children"].append(name)
            self._write()

    def child(
        self, name: str, kind: str, overwrite: bool = False, inputs: dict | None = None, what: str | None = None
    ) -> RunFolder:
        """Open the child run folder ``name`` (e.g. one walk of an ablation). A run
        folder that this process creates directly inside an open one (e.g.
        ``run_scenario(out_dir=<ablation>/<walk>)``) is registered as its child too."""
        p = self.file(name)
        self._add_child(name)
        return RunFolder.create(
            p, kind, overwrite=overwrite, inputs=inputs, command=self.manifest["command"], what=what or "run folder"
        )

    def update_inputs(self, **inputs) -> None:
        """Record more of the run's inputs in the manifest."""
        self.manifest["inputs"].update(inputs)
        self._write()

    def finish(self, status: str = "complete", error: str = "") -> None:
        """Record how the run ended (one of :data:`STATUSES` but ``running``) and the
        files it holds."""
        if status not in STATUSES or status == "running":
            raise InputError(f"run status {status!r} is invalid; allowed: complete, interrupted, error")
        keep = set(self.manifest["preexisting"]) | {MANIFEST}
        with contextlib.suppress(OSError):
            self.manifest["files"] = sorted(
                e.name for e in self.path.iterdir() if e.name not in keep and e.is_file() and not e.name.startswith(".")
            )
        self.manifest.update(status=status, finished=_now(), error=str(error or ""))
        self._write()
        with contextlib.suppress(ValueError):
            _OPEN.remove(self)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r}, kind={self.manifest['kind']!r}, status={self.status!r})"


def close_open_folders(status: str, error: str = "") -> list[Path]:
    """Mark every run folder this process opened and did not finish (``status``
    ``interrupted`` or ``error``); the command line calls it when a command stops on
    an exception. Returns their paths."""
    done = []
    for folder in list(reversed(_OPEN)):
        with contextlib.suppress(OSError):
            folder.finish(status, error=error)
            done.append(folder.path)
    _OPEN.clear()
    return done


def require_complete(path, kind: str = "walk", what: str = "run folder") -> dict:
    """The manifest of ``path`` if it holds a complete run of ``kind``; else ``InputError``
    saying what is wrong (no run, an older softsole's folder, running, interrupted,
    error, another kind)."""
    p = Path(path)
    if not p.is_dir():
        raise InputError(f"{what} {str(p)!r} does not exist or is not a folder")
    m = read_manifest(p)
    if m is None:
        older = " (written by an older softsole: rerun it)" if _legacy_run(p) else ""
        raise InputError(f"{what} {str(p)!r} has no {MANIFEST}: it is not a softsole {kind} folder{older}")
    if m.get("kind") != kind:
        raise InputError(f"{what} {str(p)!r} holds a {m.get('kind')!r} run; allowed: a {kind} run")
    if m["status"] != "complete":
        why = {
            "running": "incomplete (still running, or it died without finishing)",
            "interrupted": "interrupted (its log stops early)",
            "error": f"stopped by an error ({m.get('error', '')})",
        }[m["status"]]
        raise InputError(f"{what} {str(p)!r} is {why}; allowed: a complete run")
    return m
