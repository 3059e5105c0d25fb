"""Video at real time by default (issue 22, item 6): the env renders one frame per control step and says so in
``metadata["render_fps"]``, so a plain ``RecordVideo`` plays the flight at the speed it was flown."""

import gymnasium as gym
import imageio.v3 as iio
import pytest

import hexa_gym  # noqa: F401


@pytest.mark.parametrize("control_hz", [250, 100])
def test_render_fps_is_the_control_rate(control_hz):
    env = gym.make("TiltedHexarotor-v0", physics_hz=1000, control_hz=control_hz)
    assert env.metadata["render_fps"] == control_hz == env.unwrapped.control_hz
    env.close()


def test_plain_record_video_plays_at_real_time(tmp_path):
    env = gym.make("TiltedHexarotor-v0", render_mode="rgb_array", duration=0.4, control_hz=25)
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "v"), disable_logger=True)  # no fps: the env's
    env.reset(seed=0)
    hover = env.unwrapped.params.hover_speed
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step([hover] * 6)
    env.close()
    (video,) = (tmp_path / "v").glob("*.mp4")
    frames = iio.imread(video)
    fps = iio.immeta(video)["fps"]
    assert fps == 25
    # the video lasts as long as the flight: 10 control steps (+ the reset frame; the encoder may drop the last one)
    assert abs(len(frames) / fps - 0.4) <= 1 / fps
