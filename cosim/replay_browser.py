"""Open a ``replay.html`` in headless Chromium (Playwright), for screenshots and tests.

Uses the system's Chromium (Debian's ``chromium`` package, ``/usr/bin/chromium``)
through the ``playwright`` Python package with ``executable_path``: Playwright's own
browser download is never used. ``playwright`` is a test extra (``pip install
softsole[test]``); without it, or without Chromium, :func:`find_chromium` /
:func:`open_replay` say so in one line.

``open_replay(path)`` is a context manager yielding a page on which
``window.replay`` is ready (see ``cosim/replay_assets/replay.js``), with every
console error and page error collected in ``page.replay_errors`` and every request
that would leave the machine in ``page.replay_requests`` (all are aborted: the
browser context is offline).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

#: Chromium flags that work headless as root in a container
CHROMIUM_FLAGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
VIEWS = ("three_quarter", "side", "front", "top")


def find_chromium() -> str | None:
    """Path of a Chromium executable (``$SOFTSOLE_CHROMIUM``, Debian's, or on PATH)."""
    env = os.environ.get("SOFTSOLE_CHROMIUM")
    for c in ([env] if env else []) + list(CHROMIUM_CANDIDATES):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _local(url: str) -> bool:
    return url.startswith(("file:", "data:", "blob:", "about:"))


@contextlib.contextmanager
def open_replay(path, width: int = 1100, height: int = 720, timeout_s: float = 60.0):
    """Yield a Playwright page showing the replay ``path``, offline (see module doc)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise ValueError(f"replay {str(path)!r} does not exist")
    exe = find_chromium()
    if exe is None:
        raise ValueError(
            "no Chromium found (install Debian's chromium package, or set SOFTSOLE_CHROMIUM to its executable)"
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise ValueError("the Python package playwright is needed (pip install 'softsole[test]')") from None
    with sync_playwright() as pw, tempfile.TemporaryDirectory(prefix="softsole-chromium-") as ud:
        ctx = pw.chromium.launch_persistent_context(
            ud,
            executable_path=exe,
            headless=True,
            args=list(CHROMIUM_FLAGS),
            viewport={"width": int(width), "height": int(height)},
            offline=True,
        )
        try:
            page = ctx.new_page()
            errors: list[str] = []
            requests: list[str] = []
            # the page carries its error and blocked-request logs to the caller
            page.replay_errors = errors  # type: ignore[attr-defined]
            page.replay_requests = requests  # type: ignore[attr-defined]

            def on_console(m) -> None:
                if m.type == "error":
                    errors.append(f"console: {m.text}")

            def on_pageerror(e) -> None:
                errors.append(f"pageerror: {e}")

            def on_request(r) -> None:
                if not _local(r.url):
                    requests.append(r.url)

            page.on("console", on_console)
            page.on("pageerror", on_pageerror)

            def guard(route):
                if _local(route.request.url):
                    route.continue_()
                else:
                    requests.append(route.request.url)
                    route.abort()

            page.route("**/*", guard)
            page.on("request", on_request)
            page.goto(path.as_uri())
            page.wait_for_function(
                "window.replay && window.replay.ready || document.getElementById('error').style.display === 'block'",
                timeout=timeout_s * 1000,
            )
            if not page.evaluate("!!(window.replay && window.replay.ready)"):
                raise RuntimeError("the replay page failed: " + "; ".join(errors))
            yield page
        finally:
            ctx.close()


def screenshot(
    path, png, t: float | None = None, view: str = "three_quarter", width: int = 1100, height: int = 720
) -> Path:
    """Save a PNG of the replay ``path`` at time ``t`` (s; default: mid-run) seen
    from ``view`` (one of :data:`VIEWS`)."""
    if view not in VIEWS:
        raise ValueError(f"view {view!r} is unknown; allowed: {', '.join(VIEWS)}")
    png = Path(png)
    with open_replay(path, width, height) as page:
        dur = page.evaluate("replay.duration")
        t = 0.5 * dur if t is None else float(t)
        if not (0 <= t <= dur):
            raise ValueError(f"time {t} s is outside the run (0 ... {dur:.3f} s)")
        page.evaluate(f"replay.setView('{view}'); replay.setTime({t})")
        png.parent.mkdir(parents=True, exist_ok=True)
        tmp = png.with_name(png.name + ".tmp.png")
        page.screenshot(path=str(tmp))
        os.replace(tmp, png)
        if page.replay_errors:
            raise RuntimeError("the replay page reported errors: " + "; ".join(page.replay_errors))
    return png
