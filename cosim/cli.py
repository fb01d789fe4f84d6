"""The ``softsole`` command line: one entry point, one subcommand per job.

Each package registers its own subcommands through a ``register(subparsers)``
function; heavy imports happen inside the command handlers so that
``softsole --help`` stays fast.

Exit status (:data:`EXIT_CODES`), mapped here once from what a command returns or
raises (``sole_fem.errors``):

- 0: done (for ``walk`` and ``demo``: the walk succeeded);
- 1: the walk ran but failed its success criterion (it fell, did not finish the
  plan, or ended too far from the plan's end);
- 2: bad input (``InputError``, ``ValueError``, a wrong option), found before any
  computation; one line naming the field and what is allowed;
- 3: an internal or solver failure (``SolverError`` or any other exception; also a
  walk stopped by one): one line, ``--debug`` prints the traceback;
- 130 / 143: stopped by SIGINT / SIGTERM (the run folder is marked ``interrupted``).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading
import traceback

from sole_fem.errors import InputError, SolverError

# (module, register function). Each module adds its subparsers and sets
# ``func`` (a callable taking the parsed args, returning an exit status).
REGISTRARS = [
    "walking_control.robot_cli",
    "walking_control.bench_cli",
    "cosim.walk_cli",
    "cosim.sole_compare",
    "cosim.replay_cli",
    "cosim.campaign.cli",
    "sole_fem.cli",
    "sole_fem.compare_cli",
]

EXIT_OK, EXIT_WALK_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
EXIT_SIGINT, EXIT_SIGTERM = 130, 143
EXIT_CODES = {
    EXIT_OK: "done (walk, demo: the walk succeeded)",
    EXIT_WALK_FAILED: "the walk failed its success criterion (fell, plan not completed, final COM too far)",
    EXIT_BAD_INPUT: "bad input, refused before any computation (one line names the field)",
    EXIT_INTERNAL: "internal or solver failure (one line; --debug prints the traceback)",
    EXIT_SIGINT: "stopped by SIGINT (Ctrl-C); the run folder is marked interrupted",
    EXIT_SIGTERM: "stopped by SIGTERM; the run folder is marked interrupted",
}


class CliError(InputError):
    """A user error: printed as one line, exit status 2."""


def version() -> str:
    """The installed softsole version ("unknown" when run from an uninstalled tree)."""
    try:
        from importlib.metadata import PackageNotFoundError
        from importlib.metadata import version as _v
    except ImportError:  # pragma: no cover
        return "unknown"
    try:
        return _v("softsole")
    except PackageNotFoundError:
        return "unknown"


def _epilog() -> str:
    lines = ["exit status:"] + [f"  {code:<4d}{text}" for code, text in EXIT_CODES.items()]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="softsole",
        description="Soft-soled humanoid walking: FEM sole stiffness, the Pajon et al. "
        "(Humanoids 2017) stabilizer, and an Exudyn co-simulation of an HRP-4-class robot.",
        epilog=_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"softsole {version()}")
    parser.add_argument("--debug", action="store_true", help="on an internal or solver failure, print the traceback")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in REGISTRARS:
        importlib.import_module(name).register(sub)
    for p in sub.choices.values():  # --debug also after the command name
        if not any("--debug" in a.option_strings for a in p._actions):
            p.add_argument(
                "--debug",
                action="store_true",
                default=argparse.SUPPRESS,
                help="on an internal or solver failure, print the traceback",
            )
        if p.epilog is None:
            p.epilog = (
                "exit status: 0 done, 1 walk failed, 2 bad input, 3 internal/solver failure, "
                "130/143 interrupted (softsole --help)"
            )
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM outside a run that stops cleanly on it (exit status 143)."""


# the stop signal this command received, if any: a library that swallows the
# KeyboardInterrupt raised in its callback (numba's compiler does) then fails with an
# error of its own, which is reported as the interruption it is
_RECEIVED: list[int] = []


def _terminate(signum, frame):
    _RECEIVED.append(signal.SIGTERM)
    raise Terminated("SIGTERM")


def _interrupt(signum, frame):
    _RECEIVED.append(signal.SIGINT)
    raise KeyboardInterrupt


def _unraisable(hook):
    """``sys.unraisablehook`` that drops the stop signal's own KeyboardInterrupt when a
    library callback could not raise it (numba's compiler, through llvmlite's ctypes
    callback, prints it with a traceback otherwise): the command reports it in one line."""

    def quiet(unraisable):
        if _RECEIVED and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        hook(unraisable)

    return quiet


@contextlib.contextmanager
def _sigterm_stops():
    """SIGTERM ends a command like Ctrl-C does (temporaries removed, open run folders
    marked) with exit status 143; runs that poll a stop (``StopSignals``) override it.
    SIGINT raises ``KeyboardInterrupt`` (exit 130) even when the process inherited it
    ignored — a shell's background job does — as the runs' own ``StopSignals`` do, so
    every command stops the same way on both signals."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _RECEIVED.clear()
    old = signal.signal(signal.SIGTERM, _terminate)
    old_int = signal.signal(signal.SIGINT, _interrupt)
    old_hook, sys.unraisablehook = sys.unraisablehook, _unraisable(sys.unraisablehook)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
        signal.signal(signal.SIGINT, old_int)
        sys.unraisablehook = old_hook


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text


def _close_folders(status: str, error: str) -> None:
    from cosim.run_folder import close_open_folders

    close_open_folders(status, error)


def main(argv: list[str] | None = None) -> int:
    from cosim import run_folder

    argv = sys.argv[1:] if argv is None else list(argv)
    run_folder.COMMAND = ["softsole", *argv]
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    name = f"softsole {args.command}"
    try:
        with _sigterm_stops():
            return int(args.func(args) or 0)
    except (InputError, ValueError) as exc:
        if _RECEIVED:
            return _stopped(name, _RECEIVED[0] == signal.SIGTERM)
        _close_folders("error", f"bad input: {_one_line(exc)}")
        print(f"{name}: error: {_one_line(exc)}", file=sys.stderr)
        if getattr(args, "debug", False):
            traceback.print_exc()
        return EXIT_BAD_INPUT
    except Exception as exc:
        if not _RECEIVED:
            return _failed(name, args, exc)
        return _stopped(name, _RECEIVED[0] == signal.SIGTERM)
    except KeyboardInterrupt as exc:
        return _stopped(name, isinstance(exc, Terminated))


def _stopped(name: str, term: bool) -> int:
    """A command stopped by SIGINT / SIGTERM: open run folders marked, one line, 130 / 143."""
    _close_folders("interrupted", "SIGTERM" if term else "KeyboardInterrupt")
    print(f"{name}: {'terminated (SIGTERM)' if term else 'interrupted'}", file=sys.stderr)
    return EXIT_SIGTERM if term else EXIT_SIGINT


def _failed(name: str, args: argparse.Namespace, exc: Exception) -> int:
    """A solver or internal failure: one line (the traceback with --debug), exit 3."""
    _close_folders("error", f"{type(exc).__name__}: {_one_line(exc)}")
    what = "solver failed" if isinstance(exc, SolverError) else f"internal error: {type(exc).__name__}"
    print(
        f"{name}: {what}: {_one_line(exc)}" + ("" if getattr(args, "debug", False) else " (--debug for the traceback)"),
        file=sys.stderr,
    )
    if getattr(args, "debug", False):
        traceback.print_exc()
    return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
