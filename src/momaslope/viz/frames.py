"""The sampled run in frame B: which logged rows become frames, every body's placement at each (the
model's forward kinematics), and what both renderers (the page's scene and the video) derive from them
alike: the slope patch under the path and the support triangle's colour by the ZMP margin."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import SlopeModel
from ..model.kinematics import rot_y
from .run_data import RunData

__all__ = ["AnimationFrames", "sample_rows", "animation_frames", "series_frames", "margin_colour", "inradius", "slope_extent",
           "homogeneous"]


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


def homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """The 4×4 transform of a rotation (3, 3) and a translation (3,)."""
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def animation_frames(run: RunData, *, fps: float = 30.0, speed: float = 1.0) -> AnimationFrames:
    """Sample ``run`` every ``speed / fps`` simulated seconds and place every body by forward kinematics.

    The placements are Pinocchio's joint and frame placements of the run's :class:`~momaslope.model.SlopeModel` in the
    slope frame S, rotated to B by ᴮR_S = Ry(−θs) (eq. 1).
    """
    return series_frames(run.model, run.series, sample_rows(run.series.time, fps=fps, speed=speed))


def series_frames(model: SlopeModel, series, rows: np.ndarray) -> AnimationFrames:
    """The frames of rows ``rows`` of ``series`` (a :class:`~momaslope.viz.run_data.RunSeries`) of a run of
    ``model``: every body placed by forward kinematics, as :func:`animation_frames` does (the Gymnasium env
    draws its episode so far with it)."""
    import pinocchio as pin
    pin_model, pin_data = model.pin_model, model.pin_data
    ids = [pin_model.getJointId(name) for name in ("platform_yaw", "wheel_left", "wheel_right")]
    arm_ids = [pin_model.getJointId(f"joint_{index}") for index in range(1, model.n_joints + 1)]
    if any(index >= pin_model.njoints for index in ids + arm_ids):
        raise RuntimeError("the Pinocchio model lacks the platform, wheel or arm joints this module expects")
    rotation = homogeneous(rot_y(-model.slope), np.zeros(3))
    zeta = series.zeta[rows]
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
    contacts = series.normal_forces is not None
    return AnimationFrames(
        times=series.time[rows], rows=rows, platform=platform, wheels=wheels, joints=joints,
        end_effector=end_effector, desired=series.desired_position[rows],
        position_error_mm=1e3 * np.linalg.norm(series.position_error[rows], axis=1), force=series.force[rows],
        normal_forces=series.normal_forces[rows] if contacts else None,
        zmp_margin=series.zmp_margin[rows] if contacts else None,
        slope_deg=model.slope_deg, duration_s=float(series.time[-1] - series.time[0]))


def margin_colour(margin: np.ndarray, reference: float) -> np.ndarray:
    """RGB (K, 3) in [0, 1]: red at margin ≤ 0 (ZMP outside), yellow at half the reference, green above it."""
    fraction = np.clip(np.asarray(margin, dtype=float) / reference, 0.0, 1.0)
    red = np.clip(2.0 * (1.0 - fraction), 0.0, 1.0)
    green = np.clip(2.0 * fraction, 0.0, 1.0)
    return np.column_stack([0.9 * red, 0.75 * green, 0.15 * np.ones_like(fraction)])


def inradius(points: np.ndarray) -> float:
    """Radius of the circle inscribed in a triangle (the largest possible margin of a point inside it)."""
    a, b, c = (np.linalg.norm(points[i] - points[j]) for i, j in ((1, 2), (2, 0), (0, 1)))
    points = np.column_stack([points[:, :2], np.zeros(3)])
    area = 0.5 * np.linalg.norm(np.cross(points[1] - points[0], points[2] - points[0]))
    return float(2.0 * area / max(a + b + c, 1e-12))


def slope_extent(frames: AnimationFrames, model: SlopeModel, *,
                 margin: float = 0.5) -> tuple[float, float, float, float]:
    """The slope patch (x0, x1, y0, y1) in frame S: the platform's path with a margin, on a 0.25 m grid."""
    rotation = rot_y(-model.slope)
    origins = frames.platform[:, :3, 3] @ rotation  # ˢp = (ᴮR_S)ᵀ ᴮp
    low = np.floor((origins[:, :2].min(axis=0) - margin) / 0.25) * 0.25
    high = np.ceil((origins[:, :2].max(axis=0) + margin) / 0.25) * 0.25
    return float(low[0]), float(high[0]), float(low[1]), float(high[1])
