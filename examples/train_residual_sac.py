"""
Does a learned residual beat the ANFC on a slope? (stable-baselines3, SAC)
==========================================================================

Not run when the site is built (it trains for up to 30 minutes on 2 cores): run it yourself with
``python examples/train_residual_sac.py`` (``pip install 'momaslope[rl]' stable-baselines3``), and
``--help`` for the budget, the env step and the seeds.

A SAC policy (stable-baselines3) learns a residual torque on top of the ANFC in the paper's scenario
(:class:`momaslope.envs.slope_env.SlopeTrackingEnv`, ``action="residual"``, one env step every 5 ms = 500 control
periods, the residual at most 5 % of each actuator's limit), on two copies of the env in two processes for a
wall-clock budget. Then the policy and the ANFC alone (a zero residual: ``momaslope run`` of the same
scenario, to round-off) run the whole 12 s on the same evaluation seeds, each written as a run folder; the
metrics side by side and the learning curve (episode return against env steps) are written to ``--out``, and
with ``--record`` to ``benchmarks/results/residual_sac.json`` and ``docs/residual_sac.png`` (the README's).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
METRICS = ("rms_position_error_mm", "max_position_error_mm", "position_error_at_end_mm", "rms_orientation_error_deg",
           "rms_torque_nm", "peak_torque_nm", "status")


def make_env(seed: int, *, duration_s: float | None, period_s: float, scale: float):
    """A factory of one monitored env (for SB3's vector envs)."""
    def build():
        from stable_baselines3.common.monitor import Monitor
        from momaslope.envs import SlopeTrackingEnv
        overrides = [] if duration_s is None else [f"duration_s={duration_s!r}"]
        env = SlopeTrackingEnv("paper", action="residual", base_controller="anfc", control_period_s=period_s,
                               residual_scale=scale, overrides=overrides)
        env.reset(seed=seed)
        return Monitor(env)
    return build


def train(args):
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    torch.set_num_threads(1)  # the env copies have the other core(s)
    factories = [make_env(1000 + i, duration_s=args.duration, period_s=args.period, scale=args.scale)
                 for i in range(args.envs)]
    envs = SubprocVecEnv(factories) if args.envs > 1 else DummyVecEnv(factories)
    curve = []

    class Budget(BaseCallback):
        def __init__(self):
            super().__init__()
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    curve.append((self.num_timesteps, float(info["episode"]["r"]), time.perf_counter() - self.start))
                    print(f"{self.num_timesteps:8d} steps  return {curve[-1][1]:10.2f}  {curve[-1][2]:7.0f} s",
                          flush=True)
            return time.perf_counter() - self.start < args.budget_s

    model = SAC("MlpPolicy", envs, learning_starts=min(1000, args.steps // 2), batch_size=256, buffer_size=200_000,
                train_freq=(1, "step"), gradient_steps=1, gamma=0.99, seed=0, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=Budget())
    wall = time.perf_counter() - start
    envs.close()
    return model, curve, wall


def evaluate(model, args, out: Path) -> dict:
    """The policy and the ANFC alone on each evaluation seed, the whole scenario, as run folders."""
    from momaslope.envs import SlopeTrackingEnv
    overrides = [] if args.eval_duration is None else [f"duration_s={args.eval_duration!r}"]
    rows = {}
    for seed in args.eval_seeds:
        for label, policy in (("anfc", None), ("anfc+sac", model)):
            env = SlopeTrackingEnv("paper", action="residual", control_period_s=args.period,
                                   residual_scale=args.scale, overrides=overrides)
            observation, _ = env.reset(seed=seed)
            while True:
                action = (np.zeros(env.action_space.shape, dtype=np.float32) if policy is None
                          else policy.predict(observation, deterministic=True)[0])
                observation, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
            report = env.write_episode(out / "episodes" / f"seed-{seed}" / label, controller_label=label)
            rows.setdefault(label, []).append({"seed": seed, **{key: report.metrics[key] for key in METRICS}})
    return rows


def plot(curve, rows: dict, path: Path, title: str) -> None:
    """Left: the learning curve (episode return against env steps). Right: RMS and max position error of the ANFC
    alone and with the learned residual on each evaluation seed (the numbers printed on the bars)."""
    from matplotlib.figure import Figure
    figure = Figure(figsize=(10.0, 3.8), dpi=100)
    axes, bars = figure.subplots(1, 2, gridspec_kw={"width_ratios": [1.4, 1.0]})
    if curve:
        steps, returns, _ = np.array(curve).T
        axes.plot(steps, returns, ".", alpha=0.5, label="episode return")
        if len(returns) >= 5:
            window = max(len(returns) // 10, 3)
            smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
            axes.plot(steps[window - 1:], smooth, "-", label=f"running mean of {window}")
        axes.legend(fontsize=8)
    axes.set_xlabel("env steps (both copies)")
    axes.set_ylabel("episode return")
    axes.set_title(title, fontsize=9)
    labels = list(rows)
    seeds = [row["seed"] for row in rows[labels[0]]]
    width = 0.8 / (2 * len(labels))
    for j, label in enumerate(labels):
        for k, key in enumerate(("rms_position_error_mm", "max_position_error_mm")):
            values = [row[key] for row in rows[label]]
            offset = (2 * j + k - len(labels) + 0.5) * width
            drawn = bars.bar(np.arange(len(seeds)) + offset, values, width,
                             label=f"{label}: {'RMS' if k == 0 else 'max'}", alpha=0.9 if k == 0 else 0.5,
                             color=f"C{j}")
            bars.bar_label(drawn, fmt="%.3g", fontsize=6, rotation=90, padding=2)
    bars.set_xticks(np.arange(len(seeds)), [f"seed {seed}" for seed in seeds])
    bars.set_ylabel("position error (mm), whole run")
    bars.set_title("evaluation on the same seeds", fontsize=9)
    bars.legend(fontsize=7)
    bars.margins(y=0.25)
    figure.tight_layout()
    figure.savefig(path)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description="Train a SAC residual on the ANFC; compare on the same seeds.")
    parser.add_argument("--budget-s", type=float, default=1500.0, help="Wall-clock budget of the training (s).")
    parser.add_argument("--steps", type=int, default=1_000_000, help="Most env steps (both copies together).")
    parser.add_argument("--period", type=float, default=0.005, help="The env step (s).")
    parser.add_argument("--scale", type=float, default=0.05, help="The residual's bound / the torque limits.")
    parser.add_argument("--duration", type=float, default=None, help="Training episodes' duration (s; the paper's).")
    parser.add_argument("--eval-duration", type=float, default=None, help="Evaluation runs' duration (s).")
    parser.add_argument("--eval-seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--envs", type=int, default=2, help="Env copies, one process each.")
    parser.add_argument("--out", type=Path, default=Path("runs/residual-sac"))
    parser.add_argument("--record", action="store_true", help="Also write the README's JSON and figure.")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    model, curve, wall = train(args)
    model.save(args.out / "policy.zip")
    rows = evaluate(model, args, args.out)
    summary = {"training_wall_s": wall, "env_steps": int(model.num_timesteps), "episodes": len(curve),
               "env_step_s": args.period, "residual_scale": args.scale, "copies": args.envs,
               "learning_curve": [{"env_steps": s, "return": r, "wall_s": w} for s, r, w in curve],
               "evaluation": rows,
               "mean": {label: {key: float(np.mean([row[key] for row in items])) for key in METRICS if key != "status"}
                        for label, items in rows.items()}}
    (args.out / "residual_sac.json").write_text(json.dumps(summary, indent=2) + "\n")
    title = (f"SAC residual on the ANFC: {summary['env_steps']} steps of {args.period * 1e3:g} ms, "
             f"{wall / 60:.0f} min on {args.envs} copies")
    plot(curve, rows, args.out / "learning.png", title)
    if args.record:
        (ROOT / "benchmarks" / "results" / "residual_sac.json").write_text(json.dumps(summary, indent=2) + "\n")
        plot(curve, rows, ROOT / "docs" / "residual_sac.png", title)
    for label, means in summary["mean"].items():
        print(label, {key: round(value, 4) for key, value in means.items()})
    return summary


if __name__ == "__main__":
    main()
