"""A short demo flight (hover, a 1 N push, the drift), and videos of flights (``hexa-gym demo``).

Usage (``python experiments/demo_flight.py`` is the same)::

    hexa-gym demo                                   # open-loop hover, 1 N push from t = 2 s
    hexa-gym demo --video out.mp4                   # the same flight as a real-time mp4
    hexa-gym demo --video out.mp4 --policy adrc --scenario paper_tracking --quick
    hexa-gym demo --gif docs/assets/adrc_vs_smc_wind_shear.gif   # the README's GIF

Videos use the env's ``rgb_array`` camera (following the vehicle) through
``gymnasium.wrappers.RecordVideo`` (needs the ``video`` extra), with the flown path (orange) and the
reference (blue) drawn in (:mod:`hexa_gym.evaluation.video`).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import hexa_gym  # noqa: F401
from hexa_gym.task.observation import POSITION, REF_POSE, split_observation

PUSH_N = 1.0
"""The demo's push along x (N), from t = 2 s."""


def push_demo(video: Path | None = None, fps: float = 25.0) -> None:
    """Hover at the hover speeds (open loop) and take a 1 N push; print the drift against F t^2 / 2m."""
    env = gym.make("TiltedHexarotor-v0", duration=4.0, render_mode="rgb_array" if video else None)
    env, folder = _recording(env, video, fps)
    obs, info = env.reset(seed=0)
    hover = np.full(6, env.unwrapped.params.hover_speed)
    t0 = time.perf_counter()
    done = False
    while not done:
        if env.unwrapped.sim_time >= 2.0:
            env.unwrapped.set_external_wrench("demo_push", force_world=[PUSH_N, 0.0, 0.0])
        obs, reward, term, trunc, info = env.step(hover)
        done = term or trunc
    wall = time.perf_counter() - t0
    mass = env.unwrapped.params.mass
    env.close()
    o = split_observation(obs)
    print(f"open-loop hover, {PUSH_N:g} N push along x from t = 2 s: after {info['sim_time']:.1f} s")
    print(f"  position {np.round(o.position, 4)} m (expected x = F t^2 / 2m = {PUSH_N * 2.0**2 / (2 * mass):.4f} m)")
    print(f"  {info['sim_time'] / wall:.0f} simulated s per wall s{' (while recording)' if video else ''}")
    _finish(folder, video)


def policy_flight(video: Path, policy: str, scenario: str, time_scale: float, seed: int, fps: float = 25.0) -> None:
    """Record ``policy`` flying ``scenario`` (as in compare.py, every time x ``time_scale``) into ``video``."""
    from hexa_gym.evaluation.registry import POLICIES, check_available
    from hexa_gym.evaluation.runner import fly, make_env
    from hexa_gym.evaluation.scenarios import get_scenario

    reason = check_available(policy)
    if reason:
        raise SystemExit(reason)
    sc = get_scenario(scenario, time_scale)
    env, tap = make_env(sc, POLICIES[policy].control_hz, render_mode="rgb_array")
    ctrl = POLICIES[policy].build(env, sc.observer_on_after_s)
    env, folder = _recording(env, video, fps)
    log = fly(env, tap, ctrl, seed)
    env.close()
    print(f"{policy} on {scenario}: {log.t[-1] if len(log) else 0:.1f} s flown"
          f"{', crashed: ' + str(log.crash_reason) if log.crashed else ''}")  # fmt: skip
    _finish(folder, video)


def _recording(env: gym.Env, video: Path | None, fps: float) -> tuple[gym.Env, str | None]:
    if video is None:
        return env, None
    from hexa_gym.evaluation.video import RealTimeRecordVideo, TrailOverlay

    folder = tempfile.mkdtemp(prefix="hexa_video_")
    env = RealTimeRecordVideo(TrailOverlay(env), f"{folder}/v", fps=fps, name_prefix="flight", disable_logger=True)
    return env, folder


def _finish(folder: str | None, video: Path | None) -> None:
    if folder is None or video is None:
        return
    files = sorted(Path(folder).glob("v/*.mp4"))
    if not files:
        raise RuntimeError(f"no video was written into {folder}")
    video.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(files[0]), video)
    shutil.rmtree(folder, ignore_errors=True)
    print(f"video: {video}")


def comparison_gif(path: Path, policies: tuple[str, ...] = ("adrc", "smc"), speedup: float = 4.0, fps: float = 8.0,
                   scenario: str = "paper_wind_shear") -> None:  # fmt: skip
    """Side-by-side GIF of ``policies`` in ``scenario`` (full length), ``speedup`` x real time, with strip charts."""
    import imageio.v3 as iio

    from hexa_gym.evaluation.registry import POLICIES
    from hexa_gym.evaluation.runner import make_env
    from hexa_gym.evaluation.scenarios import get_scenario
    from hexa_gym.evaluation.video import TrailOverlay, deviation_strip, label

    sc = get_scenario(scenario)
    shade = (sc.events_s[0], sc.events_s[-1])
    runs = {}
    for name in policies:
        spec = POLICIES[name]
        env, tap = make_env(sc, spec.control_hz, render_mode="rgb_array")
        env = TrailOverlay(env, trail_s=sc.duration_s)
        ctrl = spec.build(env, sc.observer_on_after_s)
        every = max(1, round(spec.control_hz * speedup / fps))
        obs, _ = env.reset(seed=sc.seeds[0])
        ctrl.reset()
        frames, t, dev, n, done = [], [], [], 0, False
        while not done:
            action, _ = ctrl.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            truth = tap.last_obs
            t.append(info["sim_time"])
            dev.append(100.0 * float(np.linalg.norm(truth[REF_POSE][:2] - truth[POSITION][:2])))
            n += 1
            done = term or trunc
            if n % every == 0 or done:
                frames.append((len(t), env.render()))
        env.close()
        runs[name] = (frames, np.array(t), np.array(dev))
        print(f"{name}: max lateral deviation {max(dev):.2f} cm, {len(frames)} frames")
    y_max = float(np.ceil(max(r[2].max() for r in runs.values())))
    out = []
    for k in range(min(len(r[0]) for r in runs.values())):
        panels = []
        for name, (frames, t, dev) in runs.items():
            i, frame = frames[k]
            top = label(frame, f"{name.upper()}  t = {t[i - 1]:4.1f} s")
            strip = deviation_strip(t[:i], dev[:i], sc.duration_s, y_max, frame.shape[1], shade_s=shade)
            panels.append(np.vstack([top, strip]))
        out.append(np.hstack([panels[0], np.full((panels[0].shape[0], 4, 3), 255, np.uint8), *panels[1:]]))
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, np.stack(out), extension=".gif", duration=1000.0 / fps, loop=0)
    print(f"gif: {path} ({len(out)} frames, {path.stat().st_size / 1e6:.2f} MB)")


def main(argv: list[str] | None = None) -> None:
    """Parse the flags and fly the demo (a bad flag exits with status 2 naming it)."""
    p = argparse.ArgumentParser(description="A demo flight; optionally recorded as a video.")
    p.add_argument("--video", type=Path, metavar="OUT.mp4", help="record the flight (real time, path drawn)")
    p.add_argument("--policy", help="fly this compare.py policy (e.g. adrc) instead of the open-loop push demo")
    p.add_argument(
        "--scenario", default="paper_tracking", help="compare.py scenario for --policy (default paper_tracking)"
    )
    p.add_argument("--quick", action="store_true", help="the scenario's short version (every time x 0.2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fps", type=float, default=25.0, help="video frame rate (default 25; real time)")
    p.add_argument("--gif", type=Path, metavar="OUT.gif", help="ADRC vs SMC under the paper's wind shear, side by side")
    args = p.parse_args(argv)
    if args.video is not None and args.video.suffix != ".mp4":
        p.error(f"--video must name an .mp4 file, got {str(args.video)!r}")
    if args.policy and args.video is None:
        p.error("--policy needs --video")
    if args.gif is not None:
        comparison_gif(args.gif)
    elif args.policy:
        from hexa_gym.evaluation.scenario import QUICK_TIME_SCALE

        time_scale = QUICK_TIME_SCALE if args.quick else 1.0
        policy_flight(args.video, args.policy, args.scenario, time_scale, args.seed, args.fps)
    else:
        push_demo(args.video, args.fps)
