"""The replay page (``cosim.replay``): arrays packed as gzip + base64, three.js
(vendored, ``cosim/replay_assets/three/SOURCE.md``) inlined, and the HTML template
filled in."""

from __future__ import annotations

import base64
import gzip
import json
from pathlib import Path

import numpy as np

__all__ = ["THREE_VERSION", "ASSETS", "pack", "pack_text", "replay_html"]

THREE_VERSION = "0.187.0"
ASSETS = Path(__file__).resolve().parent / "replay_assets"
APP_FILES = ("replay_flexible.js", "replay.js")  # the page's script, in this order
THREE_FILES = {"core": "three.core.js", "module": "three.module.js", "orbit": "OrbitControls.js"}


def pack(a, dtype="f4") -> dict:
    """An array as {dtype, shape, b64}: little-endian bytes, gzip, base64."""
    arr = np.ascontiguousarray(np.asarray(a), dtype=np.dtype(dtype).newbyteorder("<"))
    raw = gzip.compress(arr.tobytes(), compresslevel=6, mtime=0)
    return {"dtype": dtype, "shape": list(arr.shape), "b64": base64.b64encode(raw).decode("ascii")}


def pack_text(text: str) -> str:
    """Text as gzip + base64 (the inlined three.js)."""
    return base64.b64encode(gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0)).decode()


def _json_script(obj) -> str:
    """JSON safe inside a <script> element ("</" cannot close it)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def _libs() -> dict:
    out = {}
    for key, name in THREE_FILES.items():
        p = ASSETS / "three" / name
        if not p.is_file():
            raise ValueError(
                f"the replay needs {p} (three.js {THREE_VERSION}, shipped with softsole); reinstall the package"
            )
        out[key] = pack_text(p.read_text(encoding="utf-8"))
    return out


def replay_html(scene: dict) -> str:
    """The self-contained page for ``scene`` (from :func:`build_replay`)."""
    template = (ASSETS / "replay.html").read_text(encoding="utf-8")
    app = "\n".join((ASSETS / name).read_text(encoding="utf-8") for name in APP_FILES)
    title = " ".join(str(scene["run"].get(k)) for k in ("scenario", "mode", "sole"))
    parts = {
        "{{TITLE}}": f"softsole replay: {title}".replace("<", "&lt;"),
        "{{LIBS}}": _json_script(_libs()),
        "{{SCENE}}": _json_script(scene),
        "{{APP}}": app.replace("</script", "<\\/script"),
    }
    for key in parts:
        if template.count(key) != 1:
            raise RuntimeError(f"replay template: {key} must appear once")
    for key, value in parts.items():
        template = template.replace(key, value)
    return template
