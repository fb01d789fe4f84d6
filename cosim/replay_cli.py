"""``softsole replay DIR``: open (or serve, or screenshot) a run's 3-D replay.

Prints the path of ``DIR/replay.html`` (building it from ``log.npz`` and
``summary.json`` first when it is missing or with ``--rebuild``) and opens it in the
default browser; ``--serve`` serves ``DIR`` on localhost instead (for a remote
machine: forward the port, e.g. ``ssh -L 8765:localhost:8765 host``, then open the
printed URL); ``--screenshot PNG`` saves a picture through headless Chromium.
"""

from __future__ import annotations

import functools
import http.server
from pathlib import Path

DEFAULT_PORT = 8765


def register(sub) -> None:
    p = sub.add_parser(
        "replay", help="open a run's 3-D replay (replay.html) in the browser", description=__doc__.split("\n\n", 1)[1]
    )
    p.add_argument("run_dir", metavar="DIR", help="a run folder (softsole walk --out DIR)")
    p.add_argument("--rebuild", action="store_true", help="rebuild replay.html from log.npz and summary.json")
    p.add_argument("--no-open", action="store_true", help="only print the path")
    p.add_argument("--serve", action="store_true", help="serve DIR on localhost (Ctrl-C stops)")
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port for --serve (default {DEFAULT_PORT}; 0 picks a free one)"
    )
    p.add_argument("--host", default="127.0.0.1", help="address for --serve (default 127.0.0.1)")
    p.add_argument("--screenshot", metavar="PNG", help="save a screenshot (headless Chromium)")
    p.add_argument("--time", type=float, default=None, help="time of the screenshot [s]")
    p.add_argument("--view", default="three_quarter", help="camera of the screenshot: three_quarter, side, front, top")
    p.set_defaults(func=run)


def ensure_replay(run_dir, rebuild: bool = False) -> Path:
    """``DIR/replay.html``, built from the run's logs if missing (or ``rebuild``)."""
    d = Path(run_dir)
    if not d.is_dir():
        raise ValueError(f"DIR {str(d)!r} is not a folder (expected a run folder written by softsole walk --out DIR)")
    path = d / "replay.html"
    if rebuild or not path.is_file():
        from cosim.replay import write_replay

        write_replay(d, path)
    return path.resolve()


def make_server(directory, host: str = "127.0.0.1", port: int = DEFAULT_PORT):
    """A threading HTTP server for ``directory`` (not started)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port {port!r} is invalid; allowed: an integer 0 ... 65535")

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):  # one line per request is noise here
            pass

    handler = functools.partial(Quiet, directory=str(directory))
    try:
        return http.server.ThreadingHTTPServer((host, port), handler)
    except OSError as exc:
        raise ValueError(f"port {port} on {host} cannot be used: {exc.strerror}") from None


def run(args) -> int:
    path = ensure_replay(args.run_dir, args.rebuild)
    print(path)
    if args.screenshot:
        from cosim.replay_browser import screenshot

        print(screenshot(path, args.screenshot, t=args.time, view=args.view))
        return 0
    if args.serve:
        srv = make_server(path.parent, args.host, args.port)
        host, port = srv.server_address[:2]
        print(f"serving on http://{host}:{port}/{path.name} (Ctrl-C stops)", flush=True)
        try:
            srv.serve_forever()
        except KeyboardInterrupt:
            pass
        finally:
            srv.server_close()
        return 0
    if not args.no_open:
        import webbrowser

        if not webbrowser.open(path.as_uri()):
            print("no browser found here: open the file above in one, or use --serve")
    return 0
