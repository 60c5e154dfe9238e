"""See a run: the robot on the slope as an interactive 3-D scene in one HTML file, or as a video.

``animate_run("runs/paper")`` reads a run folder written by ``momaslope run`` (``scenario.toml``,
``timeseries.csv``), samples the logged states every ``speed / fps`` simulated seconds, places every body
with the model's forward kinematics (Pinocchio frame placements of :class:`~momaslope.SlopeModel`,
eqs. 1–2 of Liu & Li: ᴮT = Ry(−θs)·ˢT) and writes ``animation.html``: meshcat's three.js viewer
(``meshcat/viewer/dist/main.min.js``, inlined), the scene as meshcat's own msgpack command stream (what
its static-HTML export embeds, built here without its zmq server; gzip'd when it holds meshes), and a
small player that sets the bodies' transforms frame by frame. Nothing is fetched at view time.
``render_video`` draws the same scene with Matplotlib into an MP4 (ffmpeg from ``imageio-ffmpeg``) or a
GIF (Pillow).

What is drawn: the slope (a wedge whose side shows the angle, a grid every 0.25 m on its surface), the
platform (the body as the box of uniform density with the body's mass and inertia, the two wheels
turning with φ_L, φ_R, the caster), a URDF arm's visual meshes (the files inlined, each on the chain joint
that moves its link, see :func:`robot_geometry`), else the arm's links as cylinders along each DH row (d
along z_{i−1}, then a along x_i) or from joint to joint, the desired end-effector path and the actual
trace up to the current time, F_ext as an arrow while it acts, and, if the time series has
:data:`~momaslope.viz.run_data.CONTACT_COLUMNS`, the three normal forces as arrows and the support triangle coloured by the ZMP's
margin. Geometry comes from the robot file.

Modules: :mod:`.run_data` (reading the run folder: the only place that names the log's columns),
:mod:`.geometry` (the robot's shapes and URDF meshes), :mod:`.frames` (the sampled rows and placements),
:mod:`.scene` (the three.js scene), :mod:`.page` (the HTML file, from the package data
``data/animation.html`` and ``data/animation.js``), :mod:`.video` (MP4/GIF); this module re-exports their
public names and holds :func:`animate_run`.
"""

from __future__ import annotations

import math
from pathlib import Path

from .._extras import require
from ..runs.folders import ANIMATION
from .frames import AnimationFrames, animation_frames, margin_colour, sample_rows
from .geometry import MeshPart, RobotGeometry, robot_geometry
from .page import read_animation_data, write_animation_html
from .run_data import CONTACT_COLUMNS, RunData, RunFolderError, load_run
from .video import render_video

__all__ = ["RunFolderError", "RunData", "RobotGeometry", "MeshPart", "AnimationFrames", "CONTACT_COLUMNS",
           "ANIMATION", "load_run", "robot_geometry", "sample_rows", "animation_frames", "write_animation_html",
           "render_video", "animate_run", "margin_colour", "read_animation_data"]

_FORMATS = ("html", "mp4", "gif")


def animate_run(run_dir: str | Path, out: str | Path | None = None, *, fps: float = 30.0, speed: float = 1.0,
                fmt: str | None = None, meshes: bool = True) -> Path:
    """Animate the run in ``run_dir`` into ``out`` (default ``run_dir/animation.html``, or ``.mp4``/``.gif``).

    ``fmt`` is ``"html"``, ``"mp4"`` or ``"gif"`` (default: from the suffix of ``out``, else html).
    Frames are sampled every ``speed / fps`` simulated seconds: the file plays at ``fps`` frames per
    second of wall time showing ``speed`` simulated seconds per second (the HTML player's initial speed).
    ``meshes=False`` draws a URDF arm's links as segments instead of its visual meshes.

    Raises
    ------
    RunFolderError
        If ``run_dir`` is not a run folder or its files are malformed.
    ValueError
        If ``fps``, ``speed`` or ``fmt`` are out of range.
    OSError
        If the output cannot be written.
    MissingExtra
        If the ``viz`` extra (meshcat, imageio-ffmpeg) is not installed.
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 240):
        raise ValueError(f"fps must be in (0, 240], got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and 0 < speed <= 100):
        raise ValueError(f"speed must be in (0, 100], got {speed!r}")
    if fmt is None:
        suffix = Path(out).suffix.lower().lstrip(".") if out is not None else ""
        fmt = suffix if suffix in _FORMATS else "html"
    if fmt not in _FORMATS:
        raise ValueError(f"format must be one of {', '.join(_FORMATS)}, got {fmt!r}")
    suffix = Path(out).suffix.lower() if out is not None else ""
    if fmt != "html" and out is not None and suffix != f".{fmt}":
        raise ValueError(f"--out {out}: a {fmt} file must end in .{fmt}")
    if fmt == "html" and suffix in (".mp4", ".gif"):
        raise ValueError(f"--out {out}: an HTML animation cannot be written to a {suffix} file")
    require("viz", f"the {fmt} animation", modules=("meshcat",) if fmt == "html" else
            ("imageio_ffmpeg",) if fmt == "mp4" else ())
    run = load_run(run_dir)
    out = Path(out) if out is not None else Path(run_dir) / (ANIMATION if fmt == "html" else f"animation.{fmt}")
    if out.is_dir():
        raise OSError(f"{out}: is a folder")
    if not out.parent.is_dir():
        raise OSError(f"{out}: folder {out.parent} does not exist")
    frames = animation_frames(run, fps=fps, speed=speed)
    title = f"{run.name}: {run.model.robot.name} on a {run.model.slope_deg:g}° slope"
    if fmt == "html":
        return write_animation_html(frames, run.model, out, title=title, speed=speed, meshes=meshes)
    return render_video(frames, run.model, out, fps=fps, title=title, meshes=meshes)
