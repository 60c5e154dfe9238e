"""The animation's HTML page: one self-contained file with meshcat's viewer bundle, the scene as meshcat's
msgpack command stream, the per-frame data as JSON and the player (the page and the player are the package
data files ``data/animation.html`` and ``data/animation.js``); and the reading of that data back."""

from __future__ import annotations

import base64
import gzip
import json
import math
from pathlib import Path

import numpy as np

from .._extras import require
from ..model import SlopeModel
from .frames import AnimationFrames
from .scene import Scene, build_scene

__all__ = ["write_animation_html", "read_animation_data"]


def _b64(array: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def _page_file(name: str) -> str:
    """A file of the page, package data in ``momaslope/viz/data``: ``animation.html`` (the page, with the
    placeholders ``__TITLE__``, ``__DATA__``, ``__VIEWER__`` and ``__PLAYER__``) or ``animation.js`` (the player)."""
    from importlib.resources import files
    return (files(__package__) / "data" / name).read_text(encoding="utf-8")


def _viewer_bundle() -> str:
    from importlib.resources import files
    return (files("meshcat") / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")


def _camera(bounds: np.ndarray) -> dict:
    """An oblique view from the −Y side and above that frames ``bounds`` (frame B) with 40° of view."""
    centre = bounds.mean(axis=0)
    radius = 0.5 * float(np.linalg.norm(bounds[1] - bounds[0])) + 0.7
    direction = np.array([-0.45, -1.0, 0.5])
    direction /= np.linalg.norm(direction)
    distance = 0.72 * radius / math.sin(math.radians(20))
    return {"target": centre.tolist(), "position": (centre + distance * direction).tolist()}


def _payload(frames: AnimationFrames, scene: Scene, *, title: str, speed: float) -> dict:
    import umsgpack
    stream = b"".join(len(packed).to_bytes(4, "little") + packed
                      for packed in (umsgpack.packb(command) for command in scene.commands))
    packed = bool(scene.meshes)  # the mesh files shrink about 3×; without them the page loads synchronously
    if packed:
        stream = gzip.compress(stream, compresslevel=6, mtime=0)
    nodes = []
    for path, matrices, visible in scene.nodes:
        column_major = np.transpose(matrices, (0, 2, 1)).reshape(len(matrices), 16)
        nodes.append({"path": path, "matrices": _b64(column_major, "<f4"),
                      "visible": None if visible is None else _b64(visible, "u1")})
    extras = {}
    for key, value in scene.extras.items():
        extras[key] = _b64(value, "<f8") if isinstance(value, np.ndarray) else value
    return {"format": "momaslope-animation", "version": 1, "title": title, "count": frames.count,
            "times": _b64(frames.times, "<f8"), "rows": _b64(frames.rows, "<i4"),
            "position_error_mm": _b64(frames.position_error_mm, "<f8"),
            "end_effector": _b64(frames.end_effector[:, :3, 3], "<f8"),
            "slope_deg": frames.slope_deg, "speed": speed,
            "commands": base64.b64encode(stream).decode("ascii"), "commands_gzip": packed,
            "nodes": nodes, "extras": extras, "contacts": frames.normal_forces is not None, "meshes": scene.meshes,
            "camera": _camera(scene.bounds)}


def write_animation_html(frames: AnimationFrames, model: SlopeModel, path: str | Path, *, title: str = "",
                         speed: float = 1.0, meshes: bool = True) -> Path:
    """Write the interactive scene of ``frames`` into one self-contained HTML file; return its path.

    The file holds meshcat's viewer bundle, the scene as meshcat commands (msgpack; gzip'd if it holds
    meshes, inflated by the browser's ``DecompressionStream``) and, as JSON in
    ``<script id="momaslope-data">``, the per-frame transforms (column-major 4×4, float32, frame B)
    and readouts. URL parameters: ``?t=SECONDS`` seeks and pauses, ``?speed=X``, ``?play=0``,
    ``?robot=0`` hides the robot, ``?probe=1`` writes each mesh's bounds in frame B into ``<pre id="probe">``.
    With ``meshes`` (and a URDF arm), the URDF's visual meshes are inlined and drawn (see
    :func:`~.geometry.robot_geometry`).

    Raises
    ------
    OSError
        If the file cannot be written.
    """
    require("viz", "the animation page", modules=("meshcat",))
    scene = build_scene(frames, model, meshes=meshes)
    data = json.dumps(_payload(frames, scene, title=title, speed=speed), separators=(",", ":"))
    data = data.replace("</", "<\\/")
    escaped = (title or "momaslope animation").replace("&", "&amp;").replace("<", "&lt;")
    page = (_page_file("animation.html").replace("__TITLE__", escaped)
            .replace("__PLAYER__", _page_file("animation.js"))
            .replace("__DATA__", data).replace("__VIEWER__", _viewer_bundle()))
    path = Path(path)
    path.write_text(page, encoding="utf-8")
    return path


def read_animation_data(path: str | Path) -> dict:
    """The JSON payload of an animation file, with the base64 arrays decoded (for checks and tools).

    ``commands`` is the scene's meshcat command stream, decoded (a list of ``set_object``/``set_transform``
    dicts); ``meshes`` the URDF visual meshes' objects (``path``, ``link``, ``file``).
    """
    text = Path(path).read_text(encoding="utf-8")
    start = text.index('<script type="application/json" id="momaslope-data">')
    start = text.index(">", start) + 1
    payload = json.loads(text[start:text.index("</script>", start)])
    decode = lambda value, dtype: np.frombuffer(base64.b64decode(value), dtype=dtype)  # noqa: E731
    count = payload["count"]
    payload["times"] = decode(payload["times"], "<f8")
    payload["rows"] = decode(payload["rows"], "<i4")
    payload["position_error_mm"] = decode(payload["position_error_mm"], "<f8")
    payload["end_effector"] = decode(payload["end_effector"], "<f8").reshape(count, 3)
    payload["nodes"] = {node["path"]: {"matrices": decode(node["matrices"], "<f4").reshape(count, 4, 4)
                                       .transpose(0, 2, 1),
                                       "visible": None if node["visible"] is None else
                                       decode(node["visible"], "u1").astype(bool)} for node in payload["nodes"]}
    payload["extras"] = {key: decode(value, "<f8") if isinstance(value, str) else value
                         for key, value in payload["extras"].items()}
    import umsgpack
    stream, commands, offset = base64.b64decode(payload["commands"]), [], 0
    if payload.get("commands_gzip"):
        stream = gzip.decompress(stream)
    while offset < len(stream):
        size = int.from_bytes(stream[offset:offset + 4], "little")
        commands.append(umsgpack.unpackb(stream[offset + 4:offset + 4 + size]))
        offset += 4 + size
    payload["commands"] = commands
    return payload
