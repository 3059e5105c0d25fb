"""Videos of flights: the env's rgb_array camera with the flown path and the reference drawn in.

PyBullet's debug lines are drawn by its GUI only, not by the TinyRenderer behind ``rgb_array``, so
the paths are projected here with the env camera's own matrices (:data:`CAMERA`, as
``TiltedHexarotorEnv.render``: 320 x 240 px, 2 m behind the vehicle, following it) and drawn with
Pillow.

* :class:`TrailOverlay`: a wrapper whose ``render()`` adds the paths (put it right around the env,
  so it sees the true state, not a noisy measurement).
* :class:`RealTimeRecordVideo`: Gymnasium's ``RecordVideo`` keeping one frame in ``control_hz / fps``,
  so a 250 Hz flight plays in real time (``RecordVideo`` itself keeps a frame per step).
* :func:`deviation_strip`, :func:`label`: the strip chart and caption of the README's side-by-side GIF.
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RecordVideo
from numpy.typing import ArrayLike, NDArray

from hexa_gym.model.kinematics import rot_x, rot_z

CAMERA = {"distance_m": 2.0, "yaw_deg": 45.0, "pitch_deg": -25.0, "fov_deg": 60.0, "near_m": 0.05, "far_m": 50.0,
          "width_px": 320, "height_px": 240}  # fmt: skip
"""The camera of ``TiltedHexarotorEnv.render`` (target: the vehicle's position; z up)."""

PATH_RGB = (255, 140, 0)
REFERENCE_RGB = (40, 90, 255)


def view_matrix(target: ArrayLike, distance_m: float, yaw_deg: float, pitch_deg: float) -> NDArray[np.float64]:
    """4x4 world-to-camera matrix of PyBullet's ``computeViewMatrixFromYawPitchRoll`` (z up, roll 0).

    The eye is ``target + Rz(yaw) Rx(pitch) (0, -distance, 0)``, looking at ``target`` with up
    ``Rz(yaw) Rx(pitch) (0, 0, 1)`` (OpenGL look-at: the camera looks along its -z).
    """
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    rot = rot_z(yaw) @ rot_x(pitch)
    target = np.asarray(target, dtype=float)
    eye = target + rot @ np.array([0.0, -distance_m, 0.0])
    up = rot @ np.array([0.0, 0.0, 1.0])
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def projection_matrix(fov_deg: float, aspect: float, near_m: float, far_m: float) -> NDArray[np.float64]:
    """4x4 OpenGL perspective matrix of PyBullet's ``computeProjectionMatrixFOV`` (vertical FOV)."""
    f = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    return np.array([
        [f / aspect, 0.0, 0.0, 0.0],
        [0.0, f, 0.0, 0.0],
        [0.0, 0.0, (far_m + near_m) / (near_m - far_m), 2.0 * far_m * near_m / (near_m - far_m)],
        [0.0, 0.0, -1.0, 0.0],
    ])  # fmt: skip


def project(points_world: ArrayLike, target: ArrayLike, camera: dict[str, float] = CAMERA) -> NDArray[np.float64]:
    """Pixel coordinates (column, row; origin top left) of world points (m) seen by the camera on ``target``.

    Points behind the camera come out as NaN.
    """
    pts = np.atleast_2d(np.asarray(points_world, dtype=float))
    w, h = camera["width_px"], camera["height_px"]
    view = view_matrix(target, camera["distance_m"], camera["yaw_deg"], camera["pitch_deg"])
    proj = projection_matrix(camera["fov_deg"], w / h, camera["near_m"], camera["far_m"])
    clip = (proj @ view @ np.c_[pts, np.ones(len(pts))].T).T
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[:, :2] / clip[:, 3:4]
    ndc[clip[:, 3] <= 0] = np.nan
    return np.c_[(ndc[:, 0] + 1.0) * 0.5 * w, (1.0 - ndc[:, 1]) * 0.5 * h]


def draw_path(frame: NDArray[np.uint8], pixels: NDArray[np.float64], rgb: tuple[int, int, int], width: int = 2) -> None:
    """Draw the polyline ``pixels`` (N x 2) into ``frame`` (H x W x 3, in place), skipping NaN points."""
    from PIL import Image, ImageDraw

    pts = [tuple(p) for p in pixels if np.all(np.isfinite(p))]
    if len(pts) < 2:
        return
    img = Image.fromarray(frame)
    ImageDraw.Draw(img).line(pts, fill=rgb, width=width)
    frame[...] = np.asarray(img)


class TrailOverlay(gym.Wrapper):
    """``render()`` returns the env's frame with the flown path and the reference path of the last ``trail_s`` s.

    Reads the position (obs[0:3]) and the reference position (obs[12:15]) of each observation, so wrap
    the env directly (inside any sensor-noise wrapper).
    """

    def __init__(self, env: gym.Env, trail_s: float = 10.0) -> None:
        super().__init__(env)
        if not (isinstance(trail_s, int | float) and math.isfinite(trail_s) and trail_s > 0):
            raise ValueError(f"trail_s must be a finite number > 0 (s), got {trail_s!r}")
        self._keep = max(2, int(trail_s * env.unwrapped.control_hz))
        self._path: list[NDArray[np.float64]] = []
        self._ref: list[NDArray[np.float64]] = []

    def _record(self, obs: Any) -> None:
        o = np.asarray(obs, dtype=float)
        self._path.append(o[0:3])
        self._ref.append(o[12:15])
        del self._path[: -self._keep], self._ref[: -self._keep]

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._path, self._ref = [], []
        self._record(obs)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._record(obs)
        return obs, reward, terminated, truncated, info

    def render(self) -> Any:
        frame = self.env.render()
        if not isinstance(frame, np.ndarray) or not self._path:
            return frame
        frame = np.array(frame)
        target = self._path[-1]  # the camera follows the vehicle
        draw_path(frame, project(np.array(self._ref), target), REFERENCE_RGB, width=1)
        draw_path(frame, project(np.array(self._path), target), PATH_RGB, width=2)
        return frame


class RealTimeRecordVideo(RecordVideo):
    """``gymnasium.wrappers.RecordVideo`` that keeps one frame in ``round(control_hz / fps)`` steps.

    The video plays at ``control_hz / every`` frames per s, in real time; rendering only the kept
    frames is what makes recording affordable (TinyRenderer: tens of ms a frame).
    """

    def __init__(self, env: gym.Env, video_folder: str, fps: float = 25.0, **kwargs: Any) -> None:
        control_hz = float(env.unwrapped.control_hz)
        if not (isinstance(fps, int | float) and 0 < fps <= control_hz):
            raise ValueError(f"fps must be a number in (0, control_hz = {control_hz:g}], got {fps!r}")
        self.every = max(1, round(control_hz / fps))
        self._calls = 0
        super().__init__(env, video_folder, fps=control_hz / self.every, **kwargs)

    def _capture_frame(self) -> None:
        self._calls += 1
        if (self._calls - 1) % self.every == 0:
            super()._capture_frame()

    def start_recording(self, video_name: str) -> None:
        self._calls = 0
        super().start_recording(video_name)


def deviation_strip(
    t_s: ArrayLike, deviation_cm: ArrayLike, t_end_s: float, y_max_cm: float, width: int, height: int = 70,
    shade_s: tuple[float, float] | None = None,
) -> NDArray[np.uint8]:  # fmt: skip
    """A small strip chart (``height`` x ``width`` x 3): deviation in cm over [0, ``t_end_s``] s, shared scale.

    ``shade_s``: a time window to shade (the disturbance).
    """
    from PIL import Image, ImageDraw

    img = Image.new("RGB", (width, height), (250, 250, 250))
    d = ImageDraw.Draw(img)
    top, bottom = 14, height - 4

    def xy(t: float, v: float) -> tuple[float, float]:
        return t / t_end_s * (width - 1), bottom - min(v, y_max_cm) / y_max_cm * (bottom - top)

    if shade_s is not None:
        d.rectangle([xy(shade_s[0], 0)[0], top, xy(shade_s[1], 0)[0], bottom], fill=(225, 232, 245))
    d.line([xy(0, 0), xy(t_end_s, 0)], fill=(160, 160, 160))
    pts = [xy(t, v) for t, v in zip(np.asarray(t_s, dtype=float), np.asarray(deviation_cm, dtype=float))]
    if len(pts) >= 2:
        d.line(pts, fill=PATH_RGB, width=2)
    d.text((3, 1), f"lateral deviation (0-{y_max_cm:g} cm)", fill=(60, 60, 60))
    return np.asarray(img)


def label(frame: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """``frame`` with ``text`` in its top-left corner."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(np.ascontiguousarray(frame))
    d = ImageDraw.Draw(img)
    d.rectangle([0, 0, 7 * len(text) + 6, 14], fill=(255, 255, 255))
    d.text((3, 1), text, fill=(0, 0, 0))
    return np.asarray(img)
