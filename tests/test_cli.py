"""The softsole entry point: --version, exit codes documented and mapped once."""

from __future__ import annotations

import subprocess
import sys

import pytest

from cosim import cli
from sole_fem.errors import InputError, SoftsoleError, SolverError


def test_error_hierarchy_keeps_value_error_as_bad_input():
    assert issubclass(InputError, ValueError) and issubclass(InputError, SoftsoleError)
    assert issubclass(SolverError, RuntimeError) and issubclass(SolverError, SoftsoleError)
    assert issubclass(cli.CliError, InputError)


def test_version_and_help_document_the_exit_codes(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("softsole ") and out.strip() != "softsole"
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    for code in ("0 ", "1 ", "2 ", "3 ", "130 ", "143 "):
        assert f"\n  {code}" in out, code
    assert "--debug" in out and "--version" in out
    with pytest.raises(SystemExit):
        cli.main(["walk", "--help"])
    assert "2 bad input, 3 internal/solver failure" in capsys.readouterr().out


def _raising(exc):
    def handler(args):
        raise exc

    return handler


@pytest.mark.parametrize(
    "exc, code, line",
    [
        (InputError("--foo must be > 0, got -1"), 2, "softsole walk: error: --foo must be > 0, got -1"),
        (ValueError("bad\nvalue"), 2, "softsole walk: error: bad value"),
        (
            SolverError("contact solve failed: try a finer mesh"),
            3,
            "softsole walk: solver failed: contact solve failed: try a finer mesh (--debug for the traceback)",
        ),
        (
            ZeroDivisionError("division by zero"),
            3,
            "softsole walk: internal error: ZeroDivisionError: division by zero (--debug for the traceback)",
        ),
        (KeyboardInterrupt(), 130, "softsole walk: interrupted"),
    ],
)
def test_exceptions_map_to_one_line_and_an_exit_code(monkeypatch, capsys, exc, code, line):
    from cosim import walk_cli

    monkeypatch.setattr(walk_cli, "cmd_walk", _raising(exc))
    assert cli.main(["walk", "--scenario", "paper_flat"]) == code
    assert capsys.readouterr().err.splitlines() == [line]


def test_debug_prints_the_traceback_before_or_after_the_command(monkeypatch, capsys):
    from cosim import walk_cli

    monkeypatch.setattr(walk_cli, "cmd_walk", _raising(SolverError("Newton failed")))
    for argv in (["--debug", "walk", "--scenario", "x"], ["walk", "--scenario", "x", "--debug"]):
        assert cli.main(argv) == 3
        err = capsys.readouterr().err
        assert err.startswith("softsole walk: solver failed: Newton failed\n")
        assert "Traceback (most recent call last)" in err and "SolverError: Newton failed" in err


def test_the_installed_entry_point_exits_2_on_bad_input():
    exe = [sys.executable, "-m", "cosim.cli"]
    r = subprocess.run([*exe, "walk", "--scenario", "moon_base"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0
    assert "softsole walk: error: scenario 'moon_base' is unknown" in r.stderr
    r = subprocess.run([*exe, "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("softsole ")


@pytest.mark.parametrize("sig, code, word", [("SIGINT", 130, "interrupted"), ("SIGTERM", 143, "terminated (SIGTERM)")])
def test_a_signal_stops_any_command_with_one_line(tmp_path, sig, code, word):
    import signal
    import time

    # a FEM that takes ~15-30 s, stopped in its solve; started with SIGINT ignored, as a
    # shell's background job is: softsole stops on it all the same
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cosim.cli",
            "stiffness",
            "--mesh",
            "44",
            "26",
            "8",
            "--out",
            str(tmp_path / "sole.json"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    try:
        # signalled once the command has announced its solve (its handlers are in place
        # by then), not after a fixed sleep that a loaded machine may not honour
        assert proc.stderr is not None
        for line in proc.stderr:
            if "this may take minutes" in line:
                break
        time.sleep(1.0)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == f"softsole stiffness: {word}"
    assert "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_a_stop_signal_a_library_callback_swallowed_prints_no_traceback(monkeypatch):
    """numba's compiler runs Python callbacks through ctypes: a SIGINT's KeyboardInterrupt
    raised there is 'unraisable' and Python prints it with a traceback; after a stop signal
    the command's hook drops it (and only it), the command then reports one line."""
    import types

    from cosim import cli

    seen = []
    hook = cli._unraisable(seen.append)
    event = types.SimpleNamespace(exc_value=KeyboardInterrupt())
    other = types.SimpleNamespace(exc_value=RuntimeError("a real one"))
    monkeypatch.setattr(cli, "_RECEIVED", [])
    hook(event)
    assert seen == [event]  # no stop signal yet: reported as Python would
    monkeypatch.setattr(cli, "_RECEIVED", [2])
    hook(event)
    hook(other)
    assert seen == [event, other]


@pytest.mark.parametrize("sig, code, line", [("SIGINT", 130, "interrupted"), ("SIGTERM", 143, "terminated (SIGTERM)")])
def test_a_signal_a_library_swallowed_is_still_reported_as_the_stop(monkeypatch, capsys, sig, code, line):
    # numba's compiler swallows a KeyboardInterrupt raised in its callback and then fails
    # with a RuntimeError of its own: the command still ends as interrupted, not as a crash
    import os
    import signal

    from cosim import walk_cli

    def swallowing(args):
        try:
            os.kill(os.getpid(), getattr(signal, sig))
            for _ in range(1000):  # the handler runs between bytecodes
                pass
        except KeyboardInterrupt:
            pass
        raise RuntimeError("no compiled object yet")

    monkeypatch.setattr(walk_cli, "cmd_walk", swallowing)
    assert cli.main(["walk", "--scenario", "paper_flat"]) == code
    assert capsys.readouterr().err.splitlines() == [f"softsole walk: {line}"]
    # the next command in the same process starts with no stop on record
    monkeypatch.setattr(walk_cli, "cmd_walk", _raising(ZeroDivisionError("x")))
    assert cli.main(["walk", "--scenario", "paper_flat"]) == 3
