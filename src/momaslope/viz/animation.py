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
:data:`CONTACT_COLUMNS`, the three normal forces as arrows and the support triangle coloured by the ZMP's
margin. Geometry comes from the robot file.
"""

from __future__ import annotations

import base64
import gzip
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ScenarioError
from ..model import SlopeModel
from ..model.kinematics import rot_y
from ..robot.description import RobotDescription
from ..runs.folders import ANIMATION
from .meshes import ThreeGeometry

__all__ = ["RunFolderError", "RunData", "RobotGeometry", "MeshPart", "AnimationFrames", "CONTACT_COLUMNS",
           "ANIMATION", "load_run", "robot_geometry", "sample_rows", "animation_frames", "write_animation_html",
           "render_video", "animate_run", "margin_colour", "read_animation_data"]

#: Columns of the contact forces (N, along +Z_S) and the ZMP's signed distance to the support triangle (m).
CONTACT_COLUMNS = ("normal_force_left_n", "normal_force_right_n", "normal_force_caster_n", "zmp_margin_m")
_POSITION = ("p_x", "p_y", "p_z")
_FORCE = ("f_ext_x", "f_ext_y", "f_ext_z")
_FORMATS = ("html", "mp4", "gif")


class RunFolderError(ScenarioError):
    """A folder is not a run folder written by ``momaslope run`` or its files are malformed."""


# ----------------------------------------------------------------------------------------------- input
@dataclass(frozen=True, eq=False)
class RunData:
    """What an animation needs from a run folder: the model and the logged columns."""

    folder: Path
    name: str
    model: SlopeModel
    columns: dict[str, np.ndarray]
    has_contacts: bool

    @property
    def time(self) -> np.ndarray:
        return self.columns["t"]


def _zeta_names(n_joints: int) -> list[str]:
    from ..sim.log_layout import column_names
    return column_names(n_joints)["zeta"]


def _read_columns(path: Path, wanted: list[str], optional: tuple[str, ...]) -> tuple[dict[str, np.ndarray], bool]:
    """Read the ``wanted`` (and, if all present, the ``optional``) columns of a time-series CSV."""
    try:
        with open(path, encoding="utf-8") as handle:
            header = handle.readline().strip().split(",")
    except (OSError, UnicodeDecodeError) as exc:
        raise RunFolderError(f"{path}: cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    missing = [name for name in wanted if name not in header]
    if missing:
        raise RunFolderError(f"{path}: missing column(s) {', '.join(missing)} (not a timeseries.csv written by "
                             f"momaslope run)")
    has_optional = all(name in header for name in optional)
    names = wanted + (list(optional) if has_optional else [])
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[header.index(name) for name in names],
                          ndmin=2, dtype=float)
    except ValueError as exc:
        raise RunFolderError(f"{path}: malformed ({exc})") from None
    if data.shape[0] == 0:
        raise RunFolderError(f"{path}: no rows (the run logged nothing)")
    finite = np.all(np.isfinite(data), axis=1)
    if not finite[0]:
        raise RunFolderError(f"{path}: the first row is not finite")
    if not finite.all():  # a run that stopped on a numerical failure: animate up to the first bad row
        data = data[:int(np.argmin(finite))]
    if np.any(np.diff(data[:, 0]) <= 0):
        raise RunFolderError(f"{path}: column 't' must increase strictly")
    return {name: data[:, index] for index, name in enumerate(names)}, has_optional


def load_run(folder: str | Path) -> RunData:
    """Read a run folder: its ``scenario.toml`` (robot, slope) and the columns of ``timeseries.csv``.

    Raises
    ------
    RunFolderError
        If the folder does not exist, lacks ``scenario.toml`` or ``timeseries.csv``, or they are malformed.
    """
    from ..robot import load_robot
    from ..sim.scenario import load_scenario
    from ..runs.folders import SCENARIO, TIMESERIES
    folder = Path(folder)
    if not folder.is_dir():
        raise RunFolderError(f"run folder {folder}: not a folder")
    if not (folder / SCENARIO).is_file():
        raise RunFolderError(f"run folder {folder}: no {SCENARIO} (not a run folder written by momaslope run)")
    if not (folder / TIMESERIES).is_file():
        raise RunFolderError(f"run folder {folder}: no {TIMESERIES}")
    try:
        scenario = load_scenario(folder / SCENARIO)
        robot = load_robot(scenario.robot)
    except ValueError as exc:
        raise RunFolderError(f"run folder {folder}: {exc}") from None
    model = SlopeModel(robot, scenario.slope_deg)
    wanted = ["t", *_zeta_names(robot.n_joints), *_POSITION, *(name + "_d" for name in _POSITION),
              *("e_" + name for name in _POSITION), *_FORCE]
    columns, has_contacts = _read_columns(folder / TIMESERIES, wanted, CONTACT_COLUMNS)
    return RunData(folder=folder, name=scenario.name, model=model, columns=columns, has_contacts=has_contacts)


# -------------------------------------------------------------------------------------------- geometry
@dataclass(frozen=True, eq=False)
class MeshPart:
    """A URDF visual mesh to draw: ``file`` placed by ``transform`` (4×4, scale included: mesh coordinates
    to the node's frame) on ``node`` — 0 for frame m (the platform), k for arm joint k's frame G_k."""

    node: int
    file: str
    transform: np.ndarray
    link: str


@dataclass(frozen=True)
class RobotGeometry:
    """Shapes of the robot in its own frames (m), derived from the robot file.

    body_size, body_centre : the box of uniform density with the body's mass and principal inertias
        (m(b² + c²)/12, ...), centred at the body's COM in frame m; its width is capped so the wheels show.
    wheel_radius, wheel_width : r_f, and the disc width from the diametral inertia m(3r² + w²)/12.
    link_segments : per link, the DH row's points in the joint frame (origin, d·z, the frame-i origin).
    link_radius : per link, r from the inertia about the segment (m r²/2 of a solid cylinder).
    meshes : the URDF visual meshes to draw (:class:`MeshPart`), empty for a DH arm or without meshes.
    link_has_segment : per link, whether it is drawn as segments (no mesh, or one of its meshes missing).
    """

    body_size: tuple[float, float, float]
    body_centre: tuple[float, float, float]
    wheel_radius: float
    wheel_width: float
    track: float
    caster_offset: float
    caster_radius: float
    link_segments: tuple[tuple[tuple[float, float, float], ...], ...]
    link_radius: tuple[float, ...]
    meshes: tuple = ()
    link_has_segment: tuple[bool, ...] = ()

    @property
    def contacts(self) -> np.ndarray:
        """The three contact points [left, right, caster] (3, 3) in frame m, on the slope (z_m = −r_f)."""
        return np.array([[0.0, self.track / 2, -self.wheel_radius], [0.0, -self.track / 2, -self.wheel_radius],
                         [-self.caster_offset, 0.0, -self.wheel_radius]])


def _mesh_parts(robot: RobotDescription) -> tuple[tuple, tuple[bool, ...]]:
    """The drawable visual meshes of a URDF arm and, per link, whether it still needs its segments.

    Mesh j of link k is drawn at G_k·placement_j·diag(scale_j); a mesh fixed to base_link at
    T(l_G, 0, h_m)·R_mount·placement_j·diag(scale_j) in frame m (the mount of :func:`build_pinocchio_model`).
    A missing file (warned when the robot was loaded) or a format the viewer cannot read leaves the link's
    segments drawn.
    """
    import os
    import warnings
    from ..robot.urdf import UrdfMeshWarning
    from .meshes import MESH_FORMATS, mesh_format
    arm, platform = robot.arm, robot.platform
    drawn: list = [False] * len(arm.links)  # per link: False no mesh, True drawn, None one of them is missing
    mount = np.eye(4)
    mount[:3, :3] = arm.mount_rotation
    mount[:3, 3] = (platform.mount_forward, 0.0, platform.mount_height)
    parts = []
    for mesh in arm.meshes:
        readable = mesh.file is not None and mesh_format(mesh.file) is not None and os.access(mesh.file, os.R_OK)
        if mesh.file is not None and not readable:
            reason = (f"the viewer draws {', '.join(MESH_FORMATS)} files only" if mesh_format(mesh.file) is None
                      else "cannot be read")
            warnings.warn(f"urdf {arm.urdf}: link '{mesh.link}' <visual><mesh> {mesh.filename!r}: {reason}; the "
                          f"link is drawn as a segment", UrdfMeshWarning, stacklevel=3)
        if not readable:
            if mesh.joint > 0:
                drawn[mesh.joint - 1] = None
            continue
        transform = mesh.placement @ np.diag([*mesh.scale, 1.0])
        parts.append(MeshPart(node=mesh.joint, file=mesh.file, link=mesh.link,
                              transform=mount @ transform if mesh.joint == 0 else transform))
        if mesh.joint > 0 and drawn[mesh.joint - 1] is not None:
            drawn[mesh.joint - 1] = True
    return tuple(parts), tuple(state is not True for state in drawn)


def robot_geometry(robot: RobotDescription, *, meshes: bool = True) -> RobotGeometry:
    """The shapes to draw for ``robot`` (see :class:`RobotGeometry`); ``meshes=False`` ignores URDF meshes."""
    from ..model.kinematics import dh_transform
    platform = robot.platform
    body = platform.body
    inertia = np.linalg.eigvalsh(np.asarray(body.inertia, dtype=float))
    diagonal = np.diag(np.asarray(body.inertia, dtype=float))
    order = np.argsort(np.argsort(diagonal))  # principal values assigned to the nearest axes
    ix, iy, iz = inertia[order]
    squares = 6.0 / body.mass * np.array([iy + iz - ix, ix + iz - iy, ix + iy - iz])
    size = np.sqrt(np.clip(squares, 0.0, None))
    fallback = np.array([1.3, 1.0, 0.6]) * platform.track
    size = np.where(size > 1e-3, size, fallback)
    wheels = platform.wheels
    width_square = 12.0 * wheels.inertia_diametral / wheels.mass - 3.0 * platform.wheel_radius ** 2
    wheel_width = float(np.clip(math.sqrt(max(width_square, 0.0)), 0.1 * platform.wheel_radius,
                                platform.wheel_radius))
    size[1] = min(size[1], platform.track - wheel_width - 0.01)
    segments, radii = [], []
    arm = robot.arm
    if hasattr(arm, "tip"):  # a URDF arm: each link drawn from its joint to the next joint (or the tip)
        for k in range(len(arm.links)):
            far = (arm.links[k + 1].placement if k + 1 < len(arm.links) else arm.tip)[:3, 3]
            segments.append(((0.0, 0.0, 0.0), tuple(float(value) for value in far)))
            radii.append(0.03)
    for link in (() if hasattr(arm, "tip") else arm.links):
        far = dh_transform(link.theta_offset, link.d, link.a, 0.0)[:3, 3]
        points = [(0.0, 0.0, 0.0), (0.0, 0.0, float(link.d)), tuple(float(value) for value in far)]
        segments.append(tuple(points))
        frame_i = dh_transform(link.theta_offset, link.d, link.a, link.alpha)
        axis_i = frame_i[:3, :3].T @ (-frame_i[:3, 3])  # from frame i's origin back to the joint, in frame i
        length = float(np.linalg.norm(axis_i))
        radius = 0.03
        if length > 1e-9 and link.body.mass > 0:
            unit = axis_i / length
            about_axis = float(unit @ np.asarray(link.body.inertia, dtype=float) @ unit)
            radius = math.sqrt(max(2.0 * about_axis / link.body.mass, 0.0))
        radii.append(float(np.clip(radius, 0.012, 0.08)))
    parts, has_segment = (_mesh_parts(robot) if meshes and hasattr(arm, "tip")
                          else ((), (True,) * len(segments)))
    return RobotGeometry(body_size=tuple(float(value) for value in size),
                         body_centre=tuple(float(value) for value in body.com),
                         wheel_radius=float(platform.wheel_radius), wheel_width=wheel_width,
                         track=float(platform.track), caster_offset=float(platform.caster_offset),
                         caster_radius=0.3 * float(platform.wheel_radius), link_segments=tuple(segments),
                         link_radius=tuple(radii), meshes=parts, link_has_segment=has_segment)


# ------------------------------------------------------------------------------------------- kinematics
@dataclass(frozen=True, eq=False)
class AnimationFrames:
    """The sampled run: for frame k, the row of ``timeseries.csv`` and every body's placement in frame B.

    Transforms are 4×4 homogeneous ᴮT (m): ``platform`` is frame m (origin O_m, the axle midpoint),
    ``wheels`` [left, right] the wheel joints' frames (turned by φ_L, φ_R), ``joints`` the arm's joint
    frames (DH frame i−1 turned by q_i), ``end_effector`` DH frame n. ``desired`` (K, 3) is x_d's
    position, ``force`` (K, 3) F_ext's force part in N; the contact arrays are None without the columns.
    """

    times: np.ndarray
    rows: np.ndarray
    platform: np.ndarray
    wheels: np.ndarray
    joints: np.ndarray
    end_effector: np.ndarray
    desired: np.ndarray
    position_error_mm: np.ndarray
    force: np.ndarray
    normal_forces: np.ndarray | None
    zmp_margin: np.ndarray | None
    slope_deg: float
    duration_s: float

    @property
    def count(self) -> int:
        return int(self.times.size)


def sample_rows(time: np.ndarray, *, fps: float, speed: float) -> np.ndarray:
    """Rows of the log nearest to t_0 + k·speed/fps (k = 0, 1, ...), without repeats, always the last row."""
    step = speed / fps
    targets = time[0] + step * np.arange(int(math.floor((time[-1] - time[0]) / step + 1e-9)) + 1)
    upper = np.clip(np.searchsorted(time, targets), 1, time.size - 1) if time.size > 1 else np.zeros(1, int)
    if time.size > 1:
        lower = upper - 1
        rows = np.where(np.abs(time[lower] - targets) <= np.abs(time[upper] - targets), lower, upper)
    else:
        rows = upper
    rows = np.unique(np.append(rows, time.size - 1))
    return rows


def _homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def animation_frames(run: RunData, *, fps: float = 30.0, speed: float = 1.0) -> AnimationFrames:
    """Sample ``run`` every ``speed / fps`` simulated seconds and place every body by forward kinematics.

    The placements are Pinocchio's joint and frame placements of the run's :class:`SlopeModel` in the
    slope frame S, rotated to B by ᴮR_S = Ry(−θs) (eq. 1).
    """
    import pinocchio as pin
    model = run.model
    pin_model, pin_data = model.pin_model, model.pin_data
    ids = [pin_model.getJointId(name) for name in ("platform_yaw", "wheel_left", "wheel_right")]
    arm_ids = [pin_model.getJointId(f"joint_{index}") for index in range(1, model.n_joints + 1)]
    if any(index >= pin_model.njoints for index in ids + arm_ids):
        raise RuntimeError("the Pinocchio model lacks the platform, wheel or arm joints this module expects")
    rotation = _homogeneous(rot_y(-model.slope), np.zeros(3))
    columns = run.columns
    rows = sample_rows(run.time, fps=fps, speed=speed)
    zeta = np.column_stack([columns[name] for name in _zeta_names(model.n_joints)])[rows]
    count = rows.size
    platform, wheels = np.empty((count, 4, 4)), np.empty((count, 2, 4, 4))
    joints, end_effector = np.empty((count, model.n_joints, 4, 4)), np.empty((count, 4, 4))
    for k in range(count):
        pin.framesForwardKinematics(pin_model, pin_data, zeta[k])
        placements = [rotation @ pin_data.oMi[index].homogeneous for index in ids]
        platform[k], wheels[k, 0], wheels[k, 1] = placements
        for i, index in enumerate(arm_ids):
            joints[k, i] = rotation @ pin_data.oMi[index].homogeneous
        end_effector[k] = rotation @ pin_data.oMf[model.end_effector_frame].homogeneous
    block = lambda names: np.column_stack([columns[name][rows] for name in names])  # noqa: E731
    error = block(["e_" + name for name in _POSITION])
    contacts = run.has_contacts
    return AnimationFrames(
        times=run.time[rows], rows=rows, platform=platform, wheels=wheels, joints=joints,
        end_effector=end_effector, desired=block([name + "_d" for name in _POSITION]),
        position_error_mm=1e3 * np.linalg.norm(error, axis=1), force=block(_FORCE),
        normal_forces=block(CONTACT_COLUMNS[:3]) if contacts else None,
        zmp_margin=columns[CONTACT_COLUMNS[3]][rows] if contacts else None,
        slope_deg=model.slope_deg, duration_s=float(run.time[-1] - run.time[0]))


def margin_colour(margin: np.ndarray, reference: float) -> np.ndarray:
    """RGB (K, 3) in [0, 1]: red at margin ≤ 0 (ZMP outside), yellow at half the reference, green above it."""
    fraction = np.clip(np.asarray(margin, dtype=float) / reference, 0.0, 1.0)
    red = np.clip(2.0 * (1.0 - fraction), 0.0, 1.0)
    green = np.clip(2.0 * fraction, 0.0, 1.0)
    return np.column_stack([0.9 * red, 0.75 * green, 0.15 * np.ones_like(fraction)])


def _inradius(points: np.ndarray) -> float:
    """Radius of the circle inscribed in a triangle (the largest possible margin of a point inside it)."""
    a, b, c = (np.linalg.norm(points[i] - points[j]) for i, j in ((1, 2), (2, 0), (0, 1)))
    points = np.column_stack([points[:, :2], np.zeros(3)])
    area = 0.5 * np.linalg.norm(np.cross(points[1] - points[0], points[2] - points[0]))
    return float(2.0 * area / max(a + b + c, 1e-12))


def _rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking +Y (the axis of three.js cylinders) to the unit vector ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, direction)
    sine, cosine = np.linalg.norm(axis), float(y @ direction)
    if sine < 1e-12:
        return np.eye(3) if cosine > 0 else np.diag([1.0, -1.0, -1.0])
    axis /= sine
    skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    angle = math.atan2(sine, cosine)
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


def _arrow(base: np.ndarray, vector: np.ndarray, head: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """Transforms of an arrow from ``base`` along ``vector`` (its full length): the shaft (a unit-height
    cylinder, stretched) and the head (a cone of height ``head``, shrunk for arrows shorter than 2.5 heads)."""
    length = float(np.linalg.norm(vector))
    if length < 1e-9:
        hidden = _homogeneous(np.eye(3) * 1e-6, base)
        return hidden, hidden, False
    direction = vector / length
    rotation = _rotation_y_to(direction)
    shrink = min(1.0, 0.4 * length / head)  # a short arrow gets a smaller head, so its length stays true
    shaft = length - shrink * head
    shaft_matrix = _homogeneous(rotation @ np.diag([1.0, shaft, 1.0]), base + direction * shaft / 2)
    head_matrix = _homogeneous(rotation * shrink, base + direction * (shaft + shrink * head / 2))
    return shaft_matrix, head_matrix, True


# --------------------------------------------------------------------------------------------- scene
@dataclass
class _Scene:
    """The scene in frame B: objects (meshcat commands), per-frame node transforms, per-frame extras."""

    commands: list
    nodes: list  # (path, matrices (K, 4, 4), visible (K,) bool or None)
    extras: dict
    bounds: np.ndarray  # (2, 3) min/max of the interesting region
    meshes: list  # the URDF visual meshes' objects: {"path", "link", "file"}


class _Builder:
    """Collects meshcat ``set_object``/``set_transform`` commands with deterministic UUIDs."""

    def __init__(self):
        self.commands: list = []
        self._count = 0

    def _uuid(self) -> str:
        self._count += 1
        return f"00000000-0000-4000-8000-{self._count:012d}"

    def add(self, path: str, geometry, material, transform: np.ndarray | None = None) -> None:
        import meshcat.geometry as mg
        from meshcat.commands import SetObject, SetTransform
        from meshcat.path import Path as MeshcatPath
        for element in (geometry, material, getattr(material, "map", None)):
            if element is not None:
                element.uuid = self._uuid()
        kind = {"line": mg.LineSegments, "points": mg.Points}.get(getattr(material, "_kind", ""), mg.Mesh)
        item = kind(geometry, material)
        item.uuid = self._uuid()
        entries = tuple(part for part in path.split("/") if part)
        self.commands.append(SetObject(item, path=MeshcatPath(entries)).lower())
        if transform is not None:
            self.commands.append(SetTransform(np.asarray(transform, dtype=float), MeshcatPath(entries)).lower())

    def command(self, command: dict) -> None:
        self.commands.append(command)


def _material(kind: str, colour: int, *, opacity: float = 1.0, **extra):
    import meshcat.geometry as mg
    if kind == "line":
        material = mg.LineBasicMaterial(color=colour, opacity=opacity, **extra)
        material._kind = "line"
        return material
    cls = {"lambert": mg.MeshLambertMaterial, "basic": mg.MeshBasicMaterial, "phong": mg.MeshPhongMaterial}[kind]
    return cls(color=colour, opacity=opacity, **extra)


class _Plane(ThreeGeometry):
    """A three.js PlaneGeometry (meshcat 0.3.2 has no class for it)."""

    TYPE = "PlaneGeometry"

    def __init__(self, width: float, height: float):
        super().__init__()
        self.width, self.height = width, height

    def fields(self) -> dict:
        return {"width": self.width, "height": self.height}


def _tube(points: np.ndarray, radius: float, sides: int = 6):
    """A tube mesh along a polyline: vertices (K·sides, 3), faces ((K−1)·2·sides, 3)."""
    import meshcat.geometry as mg
    count = len(points)
    tangents = np.gradient(points, axis=0) if count > 1 else np.array([[1.0, 0.0, 0.0]])
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-12)
    reference = np.where(np.abs(tangents[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    normal = np.cross(tangents, reference)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    binormal = np.cross(tangents, normal)
    angles = 2 * np.pi * np.arange(sides) / sides
    ring = np.cos(angles)[None, :, None] * normal[:, None, :] + np.sin(angles)[None, :, None] * binormal[:, None, :]
    vertices = (points[:, None, :] + radius * ring).reshape(-1, 3)
    faces = []
    for k in range(count - 1):
        for j in range(sides):
            a, b = k * sides + j, k * sides + (j + 1) % sides
            faces += [(a, a + sides, b), (b, a + sides, b + sides)]
    faces = np.array(faces if faces else [(0, 0, 0)], dtype=np.uint32)
    return mg.TriangularMeshGeometry(vertices, faces), 2 * sides * 3  # index count per segment


def _slope_extent(frames: AnimationFrames, model: SlopeModel, *,
                  margin: float = 0.5) -> tuple[float, float, float, float]:
    """The slope patch (x0, x1, y0, y1) in frame S: the platform's path with a margin, on a 0.25 m grid."""
    rotation = rot_y(-model.slope)
    origins = frames.platform[:, :3, 3] @ rotation  # ˢp = (ᴮR_S)ᵀ ᴮp
    low = np.floor((origins[:, :2].min(axis=0) - margin) / 0.25) * 0.25
    high = np.ceil((origins[:, :2].max(axis=0) + margin) / 0.25) * 0.25
    return float(low[0]), float(high[0]), float(low[1]), float(high[1])


def _import_meshcat():
    """meshcat's geometry module; its package imports its zmq server, whose pyzmq import warns."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat.geometry
    return meshcat.geometry


def _build_scene(frames: AnimationFrames, model: SlopeModel, *, meshes: bool = True) -> _Scene:
    mg = _import_meshcat()
    geometry = robot_geometry(model.robot, meshes=meshes)
    build = _Builder()
    slope = model.slope
    base_from_slope = _homogeneous(rot_y(-slope), np.zeros(3))
    sine, cosine = math.sin(slope), math.cos(slope)

    # The slope: a wedge (its side triangle shows the angle) with a grid on top.
    x0, x1, y0, y1 = _slope_extent(frames, model)
    thick = 0.01
    surface = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], dtype=float) @ rot_y(-slope).T
    bottom = surface[0, 2] - thick
    wedge_vertices = np.vstack([surface, [[x1 * cosine, y0, bottom], [x1 * cosine, y1, bottom]],
                                [[x0 * cosine, y0, bottom], [x0 * cosine, y1, bottom]]])
    wedge_faces = np.array([[0, 1, 2], [0, 2, 3],            # top (the slope)
                            [6, 4, 1], [6, 1, 0],            # near side (y = y0)
                            [7, 3, 2], [7, 2, 5],            # far side
                            [1, 4, 5], [1, 5, 2],            # uphill end (vertical)
                            [6, 7, 5], [6, 5, 4],            # bottom (horizontal)
                            [0, 3, 7], [0, 7, 6]])           # downhill lip
    build.add("/momaslope/slope/surface", mg.TriangularMeshGeometry(wedge_vertices, wedge_faces),
              _material("lambert", 0xc9c2b0))
    lines = []
    for x in np.arange(x0, x1 + 1e-9, 0.25):
        lines += [[x, y0, 0.002], [x, y1, 0.002]]
    for y in np.arange(y0, y1 + 1e-9, 0.25):
        lines += [[x0, y, 0.002], [x1, y, 0.002]]
    build.add("/momaslope/slope/grid", mg.PointsGeometry(np.array(lines, dtype=np.float32).T),
              _material("line", 0x6f6a5e), base_from_slope)
    # The angle: horizontal and slope edges on the near side, an arc, the value as a label.
    corner = np.array([x0 * cosine, y0 - 0.003, x0 * sine])
    reach = min(0.6, 0.5 * (x1 - x0))
    arc = [corner + 0.8 * reach * np.array([math.cos(a), 0, math.sin(a)]) for a in np.linspace(0, slope, 24)]
    segments = [corner, corner + [reach * 1.3, 0, 0]]
    for a, b in zip(arc[:-1], arc[1:]):
        segments += [a, b]
    build.add("/momaslope/slope/angle", mg.PointsGeometry(np.array(segments, dtype=np.float32).T),
              _material("line", 0x202020))
    label = mg.GenericTexture({"type": "_text", "text": f"{model.slope_deg:g}°", "font_size": 120,
                               "font_face": "sans-serif"})
    label_material = _material("basic", 0x000000, opacity=1.0, map=label, transparent=True)
    mid = 0.5 * slope
    label_at = corner + 1.05 * reach * np.array([math.cos(mid), 0, math.sin(mid)]) + [0.1, -0.002, 0]
    build.add("/momaslope/slope/label", _Plane(0.35, 0.35), label_material,
              _homogeneous(np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float), label_at))

    # The paths: desired (static), actual (a tube revealed up to the current frame).
    desired_tube, _ = _tube(frames.desired, 0.004)
    build.add("/momaslope/paths/desired", desired_tube, _material("lambert", 0x1a9e3f))
    trace_tube, per_segment = _tube(frames.end_effector[:, :3, 3], 0.006)
    build.add("/momaslope/paths/trace", trace_tube, _material("lambert", 0xe8590c))

    # The platform (frame m): body, caster, support triangle.
    root = "/momaslope/robot"
    body_transform = _homogeneous(np.eye(3), np.array(geometry.body_centre))
    see_through = 0.5 if frames.normal_forces is not None else 1.0  # the support triangle lies under the body
    build.add(f"{root}/platform/body", mg.Box(list(geometry.body_size)),
              _material("lambert", 0xb3261e, opacity=see_through), body_transform)
    caster_centre = np.array([-geometry.caster_offset, 0.0, -geometry.wheel_radius + geometry.caster_radius])
    build.add(f"{root}/platform/caster", mg.Sphere(geometry.caster_radius), _material("lambert", 0x333333),
              _homogeneous(np.eye(3), caster_centre))
    body_bottom = geometry.body_centre[2] - geometry.body_size[2] / 2
    strut = body_bottom - caster_centre[2]
    if strut > 1e-3:
        build.add(f"{root}/platform/caster_strut", mg.Cylinder(strut, 0.012), _material("lambert", 0x555555),
                  _homogeneous(np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float),
                               caster_centre + [0, 0, strut / 2]))
    contacts = geometry.contacts
    if frames.normal_forces is not None:
        lifted = contacts + [0, 0, 0.003]
        build.add(f"{root}/platform/support", mg.TriangularMeshGeometry(lifted, [[0, 1, 2]]),
                  _material("basic", 0x2f9e44, opacity=0.55))
        edges = np.array([lifted[0], lifted[1], lifted[1], lifted[2], lifted[2], lifted[0]], dtype=np.float32).T
        build.add(f"{root}/platform/support_edges", mg.PointsGeometry(edges), _material("line", 0x1b1b1b))

    # Wheels: tyre and a hub stripe (so the turning shows), in the wheel joint's frame (axle along Y).
    for side in ("left", "right"):
        build.add(f"{root}/wheel_{side}/tyre", mg.Cylinder(geometry.wheel_width, geometry.wheel_radius),
                  _material("lambert", 0x222222))
        stripe = mg.Box([1.6 * geometry.wheel_radius, geometry.wheel_width * 1.04, 0.22 * geometry.wheel_radius])
        build.add(f"{root}/wheel_{side}/stripe", stripe, _material("lambert", 0xf2c94c))

    # The arm: the URDF's visual meshes (inlined, parsed by three.js) on their joints' nodes; every link
    # without one: a housing along the joint axis and cylinders along the DH row (or joint to joint).
    from .meshes import mesh_geometry
    mesh_paths = []
    for number, part in enumerate(geometry.meshes):
        node = "platform" if part.node == 0 else f"link_{part.node}"
        path = f"{root}/{node}/mesh_{number}"
        shade = (0x4a5059, 0x6b7380)[part.node % 2]
        build.add(path, mesh_geometry(part.file), _material("lambert", shade), part.transform)
        mesh_paths.append({"path": path, "link": part.link, "file": part.file})
    for index, (points, radius) in enumerate(zip(geometry.link_segments, geometry.link_radius), start=1):
        if not geometry.link_has_segment[index - 1]:
            continue
        path = f"{root}/link_{index}"
        build.add(f"{path}/joint", mg.Cylinder(2.6 * radius, 1.3 * radius), _material("lambert", 0x495057),
                  _homogeneous(np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float), np.zeros(3)))
        for part, (start, end) in enumerate(zip(points[:-1], points[1:])):
            start, end = np.asarray(start), np.asarray(end)
            length = float(np.linalg.norm(end - start))
            if length < 1e-6:
                continue
            build.add(f"{path}/segment_{part}", mg.Cylinder(length, radius), _material("lambert", 0x3b7ddd),
                      _homogeneous(_rotation_y_to((end - start) / length), (start + end) / 2))
    build.add(f"{root}/end_effector/ball", mg.Sphere(0.022), _material("lambert", 0xe8590c))
    build.add(f"{root}/end_effector/axes", mg.triad(0.09).geometry, _material("line", 0xffffff, vertexColors=True))
    build.add("/momaslope/desired_point", mg.Sphere(0.03), _material("basic", 0x1a9e3f, opacity=0.35))

    # Arrows: F_ext (tip at the end-effector) and the normal forces (from the contacts, along +Z_S).
    head = 0.07
    arrows = [("force", 0xd6336c)]
    if frames.normal_forces is not None:
        arrows += [(f"normal_{name}", 0x5f3dc4) for name in ("left", "right", "caster")]
    for name, colour in arrows:
        build.add(f"/momaslope/arrows/{name}/shaft", mg.Cylinder(1.0, 0.012), _material("lambert", colour))
        build.add(f"/momaslope/arrows/{name}/head", mg.Cylinder(head, radiusTop=0.0, radiusBottom=0.03),
                  _material("lambert", colour))

    # Per-frame transforms.
    count = frames.count
    nodes = [(f"{root}/platform", frames.platform, None),
             (f"{root}/wheel_left", frames.wheels[:, 0], None), (f"{root}/wheel_right", frames.wheels[:, 1], None)]
    nodes += [(f"{root}/link_{i + 1}", frames.joints[:, i], None) for i in range(model.n_joints)]
    nodes.append((f"{root}/end_effector", frames.end_effector, None))
    desired = np.tile(np.eye(4), (count, 1, 1))
    desired[:, :3, 3] = frames.desired
    nodes.append(("/momaslope/desired_point", desired, None))
    force_scale = 0.25 / max(float(np.max(np.linalg.norm(frames.force, axis=1))), 1e-9)
    shafts, heads, visible = np.empty((count, 4, 4)), np.empty((count, 4, 4)), np.zeros(count, bool)
    for k in range(count):
        vector = frames.force[k] * force_scale
        tip = frames.end_effector[k, :3, 3]
        shafts[k], heads[k], visible[k] = _arrow(tip - vector, vector, head)
    nodes += [("/momaslope/arrows/force/shaft", shafts, visible), ("/momaslope/arrows/force/head", heads, visible)]
    extras = {"force_n": np.linalg.norm(frames.force, axis=1)}
    if frames.normal_forces is not None:
        normal_scale = 0.45 / max(float(np.max(frames.normal_forces)), 1e-9)
        normal_b = rot_y(-slope) @ np.array([0.0, 0.0, 1.0])
        for c, name in enumerate(("left", "right", "caster")):
            shafts, heads, visible = np.empty((count, 4, 4)), np.empty((count, 4, 4)), np.zeros(count, bool)
            for k in range(count):
                base = frames.platform[k, :3, :3] @ contacts[c] + frames.platform[k, :3, 3]
                value = max(float(frames.normal_forces[k, c]), 0.0) * normal_scale
                shafts[k], heads[k], visible[k] = _arrow(base, value * normal_b, head)
            nodes += [(f"/momaslope/arrows/normal_{name}/shaft", shafts, visible),
                      (f"/momaslope/arrows/normal_{name}/head", heads, visible)]
        extras["normal_forces_n"] = frames.normal_forces
        extras["zmp_margin_m"] = frames.zmp_margin
        extras["support_rgb"] = margin_colour(frames.zmp_margin, _inradius(contacts[:, :2]))
        extras["margin_reference_m"] = _inradius(contacts[:, :2])
    extras["trace_indices_per_frame"] = per_segment
    points = np.vstack([frames.platform[:, :3, 3], frames.end_effector[:, :3, 3], frames.desired])
    return _Scene(commands=build.commands, nodes=nodes, extras=extras,
                  bounds=np.vstack([points.min(axis=0), points.max(axis=0)]), meshes=mesh_paths)


# ---------------------------------------------------------------------------------------------- HTML
def _b64(array: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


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


def _payload(frames: AnimationFrames, scene: _Scene, *, title: str, speed: float) -> dict:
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


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>__TITLE__</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; font: 14px/1.35 system-ui, sans-serif; }
#meshcat-pane { position: absolute; inset: 0; }
#panel { position: absolute; left: 10px; top: 10px; background: rgba(255,255,255,0.88); padding: 8px 12px;
         border-radius: 6px; box-shadow: 0 1px 4px rgba(0,0,0,0.25); max-width: 40em; }
#panel h1 { font-size: 15px; margin: 0 0 4px 0; }
#readout { font-family: ui-monospace, monospace; white-space: pre; }
#legend span { display: inline-block; margin-right: 10px; white-space: nowrap; }
#legend i { display: inline-block; width: 12px; height: 12px; border-radius: 2px; margin-right: 4px;
            vertical-align: -1px; }
#controls { position: absolute; left: 10px; right: 10px; bottom: 10px; display: flex; gap: 10px;
            align-items: center; background: rgba(255,255,255,0.88); padding: 6px 10px; border-radius: 6px; }
#controls input[type=range] { flex: 1; }
#status { position: absolute; right: 10px; bottom: 56px; font-size: 11px; color: #555; }
#status.error { color: #b00; font-weight: bold; font-size: 14px; background: #fff; }
</style>
</head>
<body>
<script>
(function () {
  function fail(message) {
    var node = document.getElementById("status");
    var text = "error: " + message;
    document.title = text;
    if (node) { node.textContent = text; node.className = "error"; } else { window.__momaslopeError = text; }
  }
  window.addEventListener("error", function (event) { fail(event.message || String(event.error)); });
  window.addEventListener("unhandledrejection", function (event) { fail(String(event.reason)); });
})();
</script>
<div id="meshcat-pane"></div>
<div id="panel"><h1>__TITLE__</h1><div id="readout">loading…</div><div id="legend"></div></div>
<div id="controls">
  <button id="play" type="button" title="play / pause (space)">&#9654;</button>
  <input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
  <label>speed <select id="speed"></select></label>
</div>
<div id="status">loading</div>
<pre id="probe" hidden></pre>
<script type="application/json" id="momaslope-data">__DATA__</script>
<script>
__VIEWER__
</script>
<script>
__PLAYER__
</script>
</body>
</html>
"""

_PLAYER = r"""
(function () {
  "use strict";
  var status = document.getElementById("status");
  if (window.__momaslopeError) { status.textContent = window.__momaslopeError; status.className = "error"; }
  var DATA = JSON.parse(document.getElementById("momaslope-data").textContent);
  function bytes(text) {
    var binary = atob(text), out = new Uint8Array(binary.length);
    for (var i = 0; i < binary.length; i++) out[i] = binary.charCodeAt(i);
    return out;
  }
  function floats(text) { return new Float64Array(bytes(text).buffer); }
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  viewer.set_property(["Grid"], "visible", false);
  viewer.set_property(["Axes"], "visible", false);
  viewer.set_property(["Background"], "top_color", [0.96, 0.97, 0.99]);
  viewer.set_property(["Background"], "bottom_color", [0.80, 0.84, 0.89]);
  function inflate(data) {  // the gzip'd command stream (DecompressionStream: Chrome 80, Firefox 113, Safari 16.4)
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser cannot decompress the scene (no DecompressionStream): use a current browser");
    }
    var stream = new Blob([data]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer().then(function (buffer) { return new Uint8Array(buffer); });
  }
  function load(stream) {
    var view = new DataView(stream.buffer, stream.byteOffset, stream.byteLength), offset = 0;
    while (offset < stream.length) {
      var size = view.getUint32(offset, true);
      offset += 4;
      viewer.handle_command_bytearray(stream.subarray(offset, offset + size));
      offset += size;
    }
    start();
  }
  if (DATA.commands_gzip) inflate(bytes(DATA.commands)).then(load);  // with meshes: a few MB, gzip'd
  else load(bytes(DATA.commands));

  function start() {
    function toThree(p) { return [p[0], p[2], -p[1]]; }  // meshcat's scene is Z-up inside a Y-up world
    var camera = viewer.camera, target = toThree(DATA.camera.target), eye = toThree(DATA.camera.position);
    camera.fov = 40;
    camera.position.set(eye[0], eye[1], eye[2]);
    viewer.controls.target.set(target[0], target[1], target[2]);
    viewer.controls.update();

    function split(path) { return path.split("/").filter(function (s) { return s.length > 0; }); }
    var nodes = DATA.nodes.map(function (item) {
      return { node: viewer.scene_tree.find(split(item.path)), matrices: new Float32Array(bytes(item.matrices).buffer),
               visible: item.visible === null ? null : bytes(item.visible) };
    });
    var count = DATA.count, times = floats(DATA.times), error = floats(DATA.position_error_mm);
    var force = floats(DATA.extras.force_n);
    var trace = viewer.scene_tree.find(["momaslope", "paths", "trace", "<object>"]).object.geometry;
    var perSegment = DATA.extras.trace_indices_per_frame;
    var support = null, rgb = null, normals = null, margin = null;
    if (DATA.contacts) {
      support = viewer.scene_tree.find(["momaslope", "robot", "platform", "support", "<object>"]).object.material;
      rgb = floats(DATA.extras.support_rgb);
      normals = floats(DATA.extras.normal_forces_n);
      margin = floats(DATA.extras.zmp_margin_m);
    }
    var legend = [["#e8590c", "end-effector and its trace"], ["#1a9e3f", "desired path"], ["#d6336c", "F_ext"]];
    if (DATA.contacts) legend.push(["#5f3dc4", "normal forces"], ["#2f9e44", "support triangle (colour: ZMP margin)"]);
    document.getElementById("legend").innerHTML = legend.map(function (item) {
      return '<span><i style="background:' + item[0] + '"></i>' + item[1] + "</span>"; }).join("");

    var readout = document.getElementById("readout"), slider = document.getElementById("slider");
    var button = document.getElementById("play"), speedSelect = document.getElementById("speed");
    slider.max = String(count - 1);
    var current = -1;
    function show(k) {
      k = Math.max(0, Math.min(count - 1, k));
      for (var i = 0; i < nodes.length; i++) {
        var item = nodes[i];
        item.node.set_transform(item.matrices.subarray(16 * k, 16 * k + 16));
        if (item.visible !== null) item.node.object.visible = item.visible[k] === 1;
      }
      trace.setDrawRange(0, perSegment * k);
      var lines = "t = " + times[k].toFixed(2) + " s / " + times[count - 1].toFixed(2) + " s   slope " +
        DATA.slope_deg + "\u00b0\n|e_p| = " + error[k].toFixed(3) + " mm   |F_ext| = " + force[k].toFixed(1) + " N";
      if (DATA.contacts) {
        support.color.setRGB(rgb[3 * k], rgb[3 * k + 1], rgb[3 * k + 2]);
        lines += "\nN = " + normals[3 * k].toFixed(1) + ", " + normals[3 * k + 1].toFixed(1) + ", " +
          normals[3 * k + 2].toFixed(1) + " N (left, right, caster)   ZMP margin " +
          (1000 * margin[k]).toFixed(1) + " mm";
      }
      readout.textContent = lines;
      slider.value = String(k);
      current = k;
      status.dataset.frame = String(k);
      viewer.set_dirty();
    }
    function frameAt(t) {  // the last frame at or before t
      var low = 0, high = count - 1;
      while (low < high) { var mid = (low + high + 1) >> 1; if (times[mid] <= t + 1e-9) low = mid; else high = mid - 1; }
      return low;
    }
    var playing = false, simTime = times[0], last = null, speed = DATA.speed;
    [0.1, 0.25, 0.5, 1, 2, 4].concat([speed]).filter(function (v, i, a) { return a.indexOf(v) === i; })
      .sort(function (a, b) { return a - b; }).forEach(function (value) {
        var option = document.createElement("option");
        option.value = String(value); option.textContent = value + "\u00d7";
        if (value === speed) option.selected = true;
        speedSelect.appendChild(option);
      });
    function setPlaying(on) {
      playing = on; last = null;
      button.innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
      if (on && current >= count - 1) { simTime = times[0]; show(0); }
    }
    button.addEventListener("click", function () { setPlaying(!playing); });
    document.addEventListener("keydown", function (event) {
      if (event.code === "Space" && event.target === document.body) { event.preventDefault(); setPlaying(!playing); }
    });
    slider.addEventListener("input", function () { setPlaying(false); show(Number(slider.value));
                                                   simTime = times[current]; });
    speedSelect.addEventListener("change", function () { speed = Number(speedSelect.value); });
    function tick(now) {
      requestAnimationFrame(tick);
      if (!playing) return;
      if (last !== null) simTime += (now - last) / 1000 * speed;
      last = now;
      if (simTime >= times[count - 1]) { simTime = times[count - 1]; show(count - 1); setPlaying(false); return; }
      var k = frameAt(simTime);
      if (k !== current) show(k);
    }
    var query = new URLSearchParams(window.location.search);
    if (query.has("speed")) { speed = Number(query.get("speed")); }
    if (query.get("robot") === "0") viewer.scene_tree.find(["momaslope", "robot"]).object.visible = false;
    if (query.has("t")) { simTime = Number(query.get("t")); show(frameAt(simTime)); setPlaying(false); }
    else { show(0); setPlaying(query.get("play") !== "0"); }
    if (query.get("probe") === "1") {  // for checks: each mesh's vertex bounds in frame B (Z up), as placed
      var THREE = MeshCat.THREE, root = viewer.scene_tree.object, toBase = new THREE.Matrix4();
      var point = new THREE.Vector3(), probe = {};
      root.updateMatrixWorld(true);
      toBase.copy(root.matrixWorld).invert();
      DATA.meshes.forEach(function (item) {
        var path = item.path, object = viewer.scene_tree.find(split(path).concat(["<object>"])).object;
        var matrix = new THREE.Matrix4().multiplyMatrices(toBase, object.matrixWorld);
        var position = object.geometry.attributes.position, low = [Infinity, Infinity, Infinity];
        var high = [-Infinity, -Infinity, -Infinity];
        for (var i = 0; i < position.count; i++) {
          point.fromBufferAttribute(position, i).applyMatrix4(matrix);
          var xyz = [point.x, point.y, point.z];
          for (var a = 0; a < 3; a++) { low[a] = Math.min(low[a], xyz[a]); high[a] = Math.max(high[a], xyz[a]); }
        }
        probe[path] = { low: low, high: high, count: position.count, matrix: Array.from(matrix.elements) };
      });
      document.getElementById("probe").textContent = JSON.stringify(probe);
    }
    requestAnimationFrame(tick);
    if (status.className !== "error") status.textContent = "ready: " + count + " frames";
  }
})();
"""


def write_animation_html(frames: AnimationFrames, model: SlopeModel, path: str | Path, *, title: str = "",
                         speed: float = 1.0, meshes: bool = True) -> Path:
    """Write the interactive scene of ``frames`` into one self-contained HTML file; return its path.

    The file holds meshcat's viewer bundle, the scene as meshcat commands (msgpack; gzip'd if it holds
    meshes, inflated by the browser's ``DecompressionStream``) and, as JSON in
    ``<script id="momaslope-data">``, the per-frame transforms (column-major 4×4, float32, frame B)
    and readouts. URL parameters: ``?t=SECONDS`` seeks and pauses, ``?speed=X``, ``?play=0``,
    ``?robot=0`` hides the robot, ``?probe=1`` writes each mesh's bounds in frame B into ``<pre id="probe">``.
    With ``meshes`` (and a URDF arm), the URDF's visual meshes are inlined and drawn (see :func:`robot_geometry`).

    Raises
    ------
    OSError
        If the file cannot be written.
    """
    scene = _build_scene(frames, model, meshes=meshes)
    data = json.dumps(_payload(frames, scene, title=title, speed=speed), separators=(",", ":"))
    data = data.replace("</", "<\\/")
    escaped = (title or "momaslope animation").replace("&", "&amp;").replace("<", "&lt;")
    page = (_PAGE.replace("__TITLE__", escaped).replace("__PLAYER__", _PLAYER)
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



# --------------------------------------------------------------------------------------------- video
def _box_faces(size, centre) -> np.ndarray:
    half = np.asarray(size) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half + centre
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return corners[np.array(quads)]


def _apply(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ transform[:3, :3].T + transform[:3, 3]


def _mesh_hulls(parts) -> list:
    """(node, hull vertices (V, 3) in the node's frame, triangles (F, 3)) of each drawable mesh part."""
    from scipy.spatial import ConvexHull, QhullError
    from .meshes import read_mesh_vertices
    hulls, cache = [], {}
    for part in parts:
        if part.file not in cache:
            cache[part.file] = read_mesh_vertices(part.file)
        points = _apply(part.transform, cache[part.file])
        if len(points) < 4:
            continue
        try:
            hull = ConvexHull(points)
        except QhullError:  # flat or degenerate: nothing with a volume to draw
            continue
        used = np.unique(hull.simplices)
        remap = np.full(len(points), -1)
        remap[used] = np.arange(used.size)
        hulls.append((part.node, points[used], remap[hull.simplices]))
    return hulls


def render_video(frames: AnimationFrames, model: SlopeModel, path: str | Path, *, fps: float = 30.0,
                 title: str = "", dpi: int = 100, meshes: bool = True) -> Path:
    """Draw the scene of ``frames`` with Matplotlib into an MP4 (ffmpeg of ``imageio-ffmpeg``) or a GIF.

    The format follows the suffix of ``path`` (``.mp4`` or ``.gif``); ``fps`` frames per second. With
    ``meshes``, a URDF arm's visual meshes are drawn as their convex hulls (one shaded triangle collection,
    depth-sorted by Matplotlib): its 3-D axes cannot draw the full meshes' 10⁵ triangles per frame.
    """
    import matplotlib
    from matplotlib import animation as mpl_animation
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    path = Path(path)
    geometry = robot_geometry(model.robot, meshes=meshes)
    hulls = _mesh_hulls(geometry.meshes)
    figure = Figure(figsize=(9.6, 5.4), dpi=dpi)
    axes = figure.add_axes([0, 0, 1, 1], projection="3d", computed_zorder=False)  # drawn in this order
    x0, x1, y0, y1 = _slope_extent(frames, model, margin=0.25)
    rotation = rot_y(-model.slope)
    xs, ys = np.meshgrid(np.arange(x0, x1 + 1e-9, 0.25), np.arange(y0, y1 + 1e-9, 0.25))
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1) @ rotation.T
    axes.plot_surface(grid[..., 0], grid[..., 1], grid[..., 2], color="#c9c2b0", edgecolor="#8a8474",
                      linewidth=0.4, alpha=0.9, shade=False, zorder=0)
    axes.plot(*frames.desired.T, color="#1a9e3f", linewidth=1.5, label="desired path", zorder=5)
    trace, = axes.plot([], [], [], color="#e8590c", linewidth=2.0, label="end-effector trace", zorder=6)
    body = Poly3DCollection(_box_faces(geometry.body_size, geometry.body_centre), facecolor="#b3261e",
                            edgecolor="#5c120e", alpha=0.6, zorder=3)
    axes.add_collection3d(body)
    angles = np.linspace(0, 2 * np.pi, 25)
    disc = np.column_stack([geometry.wheel_radius * np.cos(angles), np.zeros_like(angles),
                            geometry.wheel_radius * np.sin(angles)])
    wheels = [Poly3DCollection([disc], facecolor="#222222", edgecolor="#000000", zorder=2) for _ in range(2)]
    for wheel in wheels:
        axes.add_collection3d(wheel)
    spokes = [axes.plot([], [], [], color="#f2c94c", linewidth=2.5, zorder=4)[0] for _ in range(2)]
    caster, = axes.plot([], [], [], "o", color="#333333", markersize=6, zorder=2)
    links = [axes.plot([], [], [], color="#3b7ddd", linewidth=6, solid_capstyle="round", zorder=7)[0]
             for _ in range(model.n_joints)]
    hull_collection = None
    if hulls:
        hull_collection = Poly3DCollection([np.zeros((3, 3))], edgecolor="none", zorder=7)
        axes.add_collection3d(hull_collection)
        light = np.array([-0.4, -0.8, 0.6]) / np.linalg.norm([-0.4, -0.8, 0.6])
        hull_rgb = np.array([[0.29, 0.31, 0.35], [0.42, 0.45, 0.50]])
    tip, = axes.plot([], [], [], "o", color="#e8590c", markersize=6, zorder=8)
    force, = axes.plot([], [], [], color="#d6336c", linewidth=3, zorder=9)
    normals = [axes.plot([], [], [], color="#5f3dc4", linewidth=2.5, zorder=9)[0] for _ in range(3)]
    support = None
    if frames.normal_forces is not None:
        support = Poly3DCollection([geometry.contacts], alpha=0.6, zorder=1)
        axes.add_collection3d(support)
        colours = margin_colour(frames.zmp_margin, _inradius(geometry.contacts[:, :2]))
    text = figure.text(0.01, 0.98, "", va="top", family="monospace", fontsize=10)
    figure.text(0.99, 0.98, title, va="top", ha="right", fontsize=11)
    points = np.vstack([grid.reshape(-1, 3), frames.end_effector[:, :3, 3]])
    low, high = points.min(axis=0), points.max(axis=0)
    axes.set_xlim(low[0], high[0]), axes.set_ylim(low[1], high[1]), axes.set_zlim(low[2], high[2])
    axes.set_box_aspect(high - low, zoom=1.3)
    axes.view_init(elev=22, azim=-70)
    axes.set_axis_off()
    axes.legend(loc="lower left", fontsize=9)
    force_scale = 0.25 / max(float(np.max(np.linalg.norm(frames.force, axis=1))), 1e-9)
    normal_b = rotation @ np.array([0.0, 0.0, 1.0])
    normal_scale = 0.0 if frames.normal_forces is None else 0.45 / max(float(np.max(frames.normal_forces)), 1e-9)

    def draw(k: int) -> None:
        platform = frames.platform[k]
        body.set_verts(_apply(platform, _box_faces(geometry.body_size, geometry.body_centre).reshape(-1, 3))
                       .reshape(6, 4, 3))
        for side in range(2):
            wheel = frames.wheels[k, side]
            wheels[side].set_verts([_apply(wheel, disc)])
            spoke = _apply(wheel, np.array([[-0.8, 0, 0], [0.8, 0, 0]]) * geometry.wheel_radius
                           + [0, (0.5 if side == 0 else -0.5) * geometry.wheel_width + 0.0, 0])
            spokes[side].set_data_3d(*spoke.T)
        caster.set_data_3d(*_apply(platform, geometry.contacts[2:3] + [0, 0, geometry.caster_radius]).T)
        for i, (segments, line) in enumerate(zip(geometry.link_segments, links)):
            if geometry.link_has_segment[i]:
                line.set_data_3d(*_apply(frames.joints[k, i], np.array(segments)).T)
        if hull_collection is not None:
            triangles, shades = [], []
            for node, points, faces in hulls:
                placed = _apply(platform if node == 0 else frames.joints[k, node - 1], points)[faces]
                normal = np.cross(placed[:, 1] - placed[:, 0], placed[:, 2] - placed[:, 0])
                normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
                brightness = 0.45 + 0.55 * np.abs(normal @ light)
                triangles.append(placed)
                shades.append(brightness[:, None] * hull_rgb[node % 2])
            hull_collection.set_verts(np.concatenate(triangles))
            hull_collection.set_facecolor(np.clip(np.concatenate(shades), 0.0, 1.0))
        end = frames.end_effector[k, :3, 3]
        tip.set_data_3d([end[0]], [end[1]], [end[2]])
        trace.set_data_3d(*frames.end_effector[:k + 1, :3, 3].T)
        vector = frames.force[k] * force_scale
        force.set_data_3d(*np.array([end - vector, end]).T)
        lines = (f"t = {frames.times[k]:6.2f} s   slope {frames.slope_deg:g}°\n|e_p| = "
                 f"{frames.position_error_mm[k]:.3f} mm   |F_ext| = {np.linalg.norm(frames.force[k]):.1f} N")
        if frames.normal_forces is not None:
            contacts = _apply(platform, geometry.contacts)
            for c in range(3):
                value = max(float(frames.normal_forces[k, c]), 0.0) * normal_scale
                normals[c].set_data_3d(*np.array([contacts[c], contacts[c] + value * normal_b]).T)
            support.set_verts([contacts])
            support.set_facecolor(colours[k])
            lines += (f"\nN = {frames.normal_forces[k, 0]:.1f}, {frames.normal_forces[k, 1]:.1f}, "
                      f"{frames.normal_forces[k, 2]:.1f} N   ZMP margin {1e3 * frames.zmp_margin[k]:.1f} mm")
        text.set_text(lines)

    suffix = path.suffix.lower()
    if suffix == ".mp4":
        import imageio_ffmpeg
        matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        writer = mpl_animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    elif suffix == ".gif":
        writer = mpl_animation.PillowWriter(fps=fps)
    else:
        raise ValueError(f"video file {path}: the suffix must be .mp4 or .gif, got {path.suffix!r}")
    with writer.saving(figure, str(path), dpi):
        for k in range(frames.count):
            draw(k)
            writer.grab_frame()
    return path


# ----------------------------------------------------------------------------------------------- entry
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
