"""Videos: RecordVideo after the install, real-time frame rate, paths projected with the env's camera (issue 13)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

from hexa_gym.evaluation.video import CAMERA, PATH_RGB, RealTimeRecordVideo, TrailOverlay, project

pytest.importorskip("moviepy", reason="the video extra")
iio = pytest.importorskip("imageio.v3")


def _hover(env):
    return np.full(6, env.unwrapped.params.hover_speed)


def _fly(env, push_from_s=None):
    env.reset(seed=0)
    while True:
        if push_from_s is not None and env.unwrapped.sim_time >= push_from_s:
            env.unwrapped.set_external_wrench("push", force_world=[2.0, 0.0, 0.0])
        _, _, term, trunc, _ = env.step(_hover(env))
        if term or trunc:
            return


def test_projection_matches_pybullets_camera_matrices():
    target = np.array([1.0, -2.0, 3.0])
    view = np.array(p.computeViewMatrixFromYawPitchRoll(target, 2.0, 45.0, -25.0, 0.0, 2)).reshape(4, 4).T
    proj = np.array(p.computeProjectionMatrixFOV(60.0, 4.0 / 3.0, 0.05, 50.0)).reshape(4, 4).T
    points = np.array([[1.0, -2.0, 3.0], [1.3, -2.0, 3.0], [1.0, -1.5, 2.8], [0.0, 0.0, 0.0]])
    clip = (proj @ view @ np.c_[points, np.ones(4)].T).T
    ndc = clip[:, :2] / clip[:, 3:]
    expected = np.c_[(ndc[:, 0] + 1) * 160, (1 - ndc[:, 1]) * 120]
    np.testing.assert_allclose(project(points, target), expected, atol=0.05)  # PyBullet's matrices are float32
    np.testing.assert_allclose(project(target, target), [[160.0, 120.0]], atol=1e-9)  # the camera looks at it
    above = project(target + [0.0, 0.0, 0.3], target)[0]
    # 0.3 m up, seen from 2 m at 25 deg down: 0.3 cos(25) across the view at a depth of 2 - 0.3 sin(25),
    # over the tan(30 deg) half-height of 120 px
    c, s = np.cos(np.radians(25.0)), np.sin(np.radians(25.0))
    np.testing.assert_allclose(above, [160.0, 120.0 - 120.0 * 0.3 * c / (2.0 - 0.3 * s) / np.tan(np.radians(30.0))])


def test_plain_record_video_works_after_the_install(tmp_path):
    env = gym.make("TiltedHexarotor-v0", render_mode="rgb_array", duration=0.1)
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "v"), fps=25, disable_logger=True
    )  # (at 30 fps moviepy drops one)
    _fly(env)
    env.close()
    (video,) = (tmp_path / "v").glob("*.mp4")
    frames = iio.imread(video)
    assert frames.shape == (0.1 * 250 + 1, 240, 320, 3)  # one frame at reset, one per control step


def test_two_seconds_real_time_video_with_the_path_drawn(tmp_path):
    env = gym.make("TiltedHexarotor-v0", render_mode="rgb_array", duration=2.0)
    env = RealTimeRecordVideo(TrailOverlay(env), str(tmp_path / "v"), fps=25, disable_logger=True)
    assert env.every == 10  # 250 Hz control, 25 frames per s
    _fly(env, push_from_s=0.5)
    env.close()
    (video,) = (tmp_path / "v").glob("*.mp4")
    frames = iio.imread(video)
    assert frames.shape == (2 * 25 + 1, CAMERA["height_px"], CAMERA["width_px"], 3)
    assert iio.immeta(video)["fps"] == 25
    # the pushed flight's path is drawn in orange by the last frame (mp4 colours are lossy: a loose match)
    orange = np.all(np.abs(frames[-1].astype(int) - PATH_RGB) < 40, axis=-1)
    assert orange.sum() > 30


def test_overlay_draws_only_the_path():
    raw = gym.make("TiltedHexarotor-v0", render_mode="rgb_array", duration=1.0)
    env = TrailOverlay(raw)
    _fly(env, push_from_s=0.2)
    drawn, plain = env.render(), raw.render()
    orange = lambda f: np.all(np.abs(f.astype(int) - PATH_RGB) < 10, axis=-1)  # noqa: E731
    assert orange(plain).sum() == 0 and orange(drawn).sum() > 30
    assert np.mean(np.any(drawn != plain, axis=-1)) < 0.02  # only a thin line changed
    env.close()


def test_bad_video_arguments_name_themselves():
    env = gym.make("TiltedHexarotor-v0", render_mode="rgb_array", duration=1.0)
    with pytest.raises(ValueError, match="fps must be a number in"):
        RealTimeRecordVideo(env, "unused", fps=1000)
    with pytest.raises(ValueError, match="trail_s must be"):
        TrailOverlay(env, trail_s=-1.0)
    env.close()
