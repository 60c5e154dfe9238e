"""``render_mode="rgb_array"``: the episode so far drawn by the project's video renderer
(:class:`momaslope.viz.video.VideoCanvas`, the scene of ``momaslope animate --format mp4``), the robot at the
env's current state.

Each :meth:`EpisodeRenderer.frame` places the bodies at the episode's logged samples (every
``integration.log_period_s``) and at the current state, builds the scene and reads its pixels: a few tenths of
a second per frame with Matplotlib's 3-D axes (the figure is small: ``SIZE_IN`` at ``DPI``), fine for videos of
evaluation episodes, not for every training step.
"""

from __future__ import annotations

import numpy as np

from ..sim.log_layout import CONTACT_NORMAL, CONTACT_ZMP_MARGIN, CONTACT_COLUMNS
from ..viz.frames import series_frames
from ..viz.run_data import RunSeries
from ..viz.video import VideoCanvas

__all__ = ["EpisodeRenderer", "SIZE_IN", "DPI"]

#: The frame's size (inches) and resolution: 640 × 360 pixels.
SIZE_IN, DPI = (6.4, 3.6), 100
_NORMAL = [CONTACT_COLUMNS.index(name) for name in CONTACT_NORMAL]
_MARGIN = CONTACT_COLUMNS.index(CONTACT_ZMP_MARGIN)


class EpisodeRenderer:
    """Frames of one env's episodes (made on the first ``render``, dropped by ``close``)."""

    def __init__(self, env):
        self.canvas = None

    def reset(self, env) -> "EpisodeRenderer":
        self.close()
        return self

    def series(self, env) -> RunSeries:
        """The logged samples of the episode and the current state, as the animation reads a run folder."""
        run, setup = env._run, env._setup
        log, layout = run.log, run.layout
        rows = log.rows
        zeta = rows[:, layout.slice("zeta")]
        qdot = rows[:, layout.slice("qdot")]
        time = rows[:, layout.slice("time")][:, 0]
        desired = rows[:, layout.slice("pose_d")][:, :3]
        force = rows[:, layout.slice("f_ext")]
        tau = rows[:, layout.slice("tau")] + rows[:, layout.slice("tau_dist")]
        now_zeta, now_qdot = env._state()
        t_now = min(run.next_step, env.plan.steps) * env.plan.period
        if time.size == 0 or t_now > time[-1]:
            reference = env._observer.reference(t_now)
            held = env._setup.disturbances
            time = np.append(time, t_now)
            zeta = np.vstack([zeta, now_zeta])
            qdot = np.vstack([qdot, now_qdot])
            desired = np.vstack([desired, reference[0, :3]])
            force = np.vstack([force, held.force(t_now)])
            tau = np.vstack([tau, env._tau_last + held.torque(t_now)])
        model = setup.plant
        position = np.array([model.pose(z)[:3] for z in zeta])
        contact = model.compiled.contact_rows(np.ascontiguousarray(zeta), np.ascontiguousarray(qdot),
                                              np.ascontiguousarray(tau), np.ascontiguousarray(force))
        return RunSeries(time=time, zeta=zeta, desired_position=desired, position_error=position - desired,
                         force=force[:, :3], normal_forces=contact[:, _NORMAL], zmp_margin=contact[:, _MARGIN])

    def frame(self, env) -> np.ndarray:
        """The RGB frame (H, W, 3) uint8 of the env now."""
        series = self.series(env)
        frames = series_frames(env._setup.plant, series, np.arange(series.time.size))
        self.close()
        self.canvas = VideoCanvas(frames, env._setup.plant, title=f"{env.scenario.name} / {env.action}",
                                  dpi=DPI, meshes=True, size_in=SIZE_IN)
        self.canvas.draw(frames.count - 1)
        return self.canvas.rgb()

    def close(self) -> None:
        self.canvas = None
