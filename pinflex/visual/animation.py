r"""Playback: mode shapes and simulated motions as sequences of drawn states.

A mode shape ``(dv, deta)`` (the velocity-space and modal parts of a column of
:attr:`~pinflex.flexible.modal.ModalResult.shapes`) is animated about its equilibrium
``(q0, eta0)`` as

    q(phi) = q0 (+) a cos(phi) dv,    eta(phi) = eta0 + a cos(phi) deta,

over one period, frame 0 at the peak. The exaggeration ``a`` is chosen so that
the largest displacement of any drawn point (rod centreline, body, joint) is
``peak_m``. A simulation ``(t, q, eta)`` is resampled at the playback rate, in
real time or at a chosen speed. :func:`build_animation` turns frames into a
meshcat animation (one transform track per drawn node).
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import meshcat.animation
import numpy as np
import pinocchio as pin

from pinflex._checks import whole_number
from pinflex.exceptions import ConfigError
from pinflex.flexible.modal import ModalResult
from pinflex.visual.scene import RobotScene

MAX_FRAMES = 1800
"""Most frames in one animation: a minute at 30 frames/s (the Delta's page grows ~31 kB a frame)."""

MODE_FRAMES = 48
"""Frames per period of an animated mode shape."""


@dataclass(frozen=True)
class Frames:
    """Drawn states at playback times.

    Attributes:
        times_s: playback time of each frame [s], increasing from 0.
        q: configurations, (n, nq).
        eta: modal coordinates, (n, nf) [m].
    """

    times_s: np.ndarray
    q: np.ndarray
    eta: np.ndarray

    def __len__(self) -> int:
        return int(self.times_s.size)


def split_shape(scene: RobotScene, modes: ModalResult, index: int) -> tuple[np.ndarray, np.ndarray]:
    """Velocity-space part dv (nv) and modal part deta (nf) of mode ``index`` (0-based)."""
    n = modes.shapes.shape[1]
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < n:
        raise ConfigError(
            f"mode index {index!r} is out of range: the result has {n} modes (0 .. {n - 1})",
            key="mode",
        )
    nv, nf = scene.model.nv, scene.nf
    shape = modes.shapes[:, int(index)]
    return shape[:nv].copy(), shape[nv : nv + nf].copy()


def _node_positions(scene: RobotScene, q: np.ndarray, eta: np.ndarray) -> np.ndarray:
    pts = [tf[:3, 3] for tf in scene.transforms(q, eta).values()]
    pts.extend(p for rod in scene.rod_points(q, eta).values() for p in rod)
    return np.array(pts)


def mode_amplitude(
    scene: RobotScene,
    q0: np.ndarray,
    eta0: np.ndarray,
    dv: np.ndarray,
    deta: np.ndarray,
    peak_m: float,
) -> float:
    """Factor ``a`` on (dv, deta) whose largest drawn displacement is ``peak_m`` [m]."""
    if not np.isfinite(peak_m) or peak_m <= 0.0:
        raise ConfigError(f"peak displacement {peak_m!r} m must be > 0", key="peak_m")
    size = max(float(np.max(np.abs(dv), initial=0.0)), float(np.max(np.abs(deta), initial=0.0)))
    if size == 0.0:
        raise ConfigError("the mode shape is zero: nothing moves", key="mode")
    eps = 1e-6 / size
    base = _node_positions(scene, q0, eta0)
    moved = _node_positions(scene, pin.integrate(scene.model, q0, eps * dv), eta0 + eps * deta)
    per_unit = float(np.max(np.linalg.norm(moved - base, axis=1))) / eps
    return peak_m / per_unit


def mode_frames(
    scene: RobotScene,
    modes: ModalResult,
    index: int,
    peak_m: float,
    period_s: float = 2.0,
    n_frames: int = MODE_FRAMES,
) -> Frames:
    """One period of mode ``index`` (0-based) about its equilibrium, frame 0 at the peak.

    Args:
        scene: what is drawn.
        modes: the modal result (its equilibrium is the rest state).
        index: which mode, 0-based in ``modes.frequencies_hz``.
        peak_m: largest drawn displacement [m] (the exaggeration).
        period_s: playback duration of one period [s].
        n_frames: frames per period.
    """
    if not np.isfinite(period_s) or period_s <= 0.0:
        raise ConfigError(f"period {period_s!r} s must be > 0", key="period_s")
    whole_number("n_frames", n_frames, minimum=2)
    dv, deta = split_shape(scene, modes, index)
    q0, eta0 = modes.equilibrium.q, modes.equilibrium.eta
    a = mode_amplitude(scene, q0, eta0, dv, deta, peak_m)
    phase = np.linspace(0.0, 2.0 * np.pi, n_frames + 1)
    amp = a * np.cos(phase)
    q = np.array([pin.integrate(scene.model, q0, s * dv) for s in amp])
    eta = eta0[None, :] + amp[:, None] * deta[None, :]
    return Frames(phase / (2.0 * np.pi) * period_s, q, eta)


def trajectory_frames(
    model: pin.Model,
    t: np.ndarray,
    q: np.ndarray,
    eta: np.ndarray,
    speed: float = 1.0,
    fps: float = 30.0,
) -> Frames:
    """Resample a simulated motion at ``fps`` frames per second of playback.

    Args:
        model: the Pinocchio model of ``q`` (configurations are interpolated on it).
        t: sample times [s], strictly increasing, (n,).
        q: configurations, (n, nq).
        eta: modal coordinates, (n, nf) [m] (nf may be 0).
        speed: playback speed (1 = real time, 0.01 = 100 times slower).
        fps: playback frame rate [1/s].
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    q = np.asarray(q, dtype=float)
    eta = np.asarray(eta, dtype=float)
    if eta.size == 0:
        eta = np.zeros((t.size, 0))
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ConfigError("t must hold at least 2 finite, strictly increasing times [s]", key="t")
    if q.shape != (t.size, model.nq):
        raise ConfigError(
            f"q has shape {q.shape}; expected ({t.size}, {model.nq}) (one row per time)", key="q"
        )
    if eta.ndim != 2 or eta.shape[0] != t.size:
        raise ConfigError(
            f"eta has shape {eta.shape}; expected ({t.size}, nf) (one row per time)", key="eta"
        )
    for value, key in ((speed, "speed"), (fps, "fps")):
        if not np.isfinite(value) or value <= 0.0:
            raise ConfigError(f"{key} = {value!r} must be > 0", key=key)
    duration = (t[-1] - t[0]) / speed
    n = int(np.floor(duration * fps + 1e-9)) + 1
    if n > MAX_FRAMES:
        raise ConfigError(
            f"the playback would have {n} frames ({duration:.3g} s at {fps:g} frames/s); "
            f"at most {MAX_FRAMES}: lower fps or raise speed",
            key="fps",
        )
    times = np.arange(n) / fps
    if times[-1] < duration - 1e-9:
        times = np.append(times, duration)
    sample = t[0] + times * speed
    idx = np.clip(np.searchsorted(t, sample, side="right") - 1, 0, t.size - 2)
    alpha = np.clip((sample - t[idx]) / (t[idx + 1] - t[idx]), 0.0, 1.0)
    qs = np.array(
        [pin.interpolate(model, q[i], q[i + 1], a) for i, a in zip(idx, alpha, strict=True)]
    )
    etas = (1.0 - alpha)[:, None] * eta[idx] + alpha[:, None] * eta[idx + 1]
    return Frames(times, qs, etas)


def _js_quaternions(transforms: np.ndarray) -> np.ndarray:
    """The ``js_quaternion`` of meshcat (x, y, z, w) of (n, 4, 4) transforms, all at once.

    The algorithm of ``meshcat.transformations.quaternion_from_matrix`` (the eigenvector
    of the largest eigenvalue of its symmetric 4x4 ``K``, negated to ``w >= 0``) on a
    stack of ``K`` in one ``eigh`` call: the same numbers to the bit, without a Python
    call per transform (most of the time of a long animation).
    """
    m = np.asarray(transforms, dtype=np.float64)
    m00, m01, m02 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    m10, m11, m12 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    m20, m21, m22 = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    k = np.zeros((m.shape[0], 4, 4))
    k[:, 0, 0] = m00 - m11 - m22
    k[:, 1, 0], k[:, 1, 1] = m01 + m10, m11 - m00 - m22
    k[:, 2, 0], k[:, 2, 1], k[:, 2, 2] = m02 + m20, m12 + m21, m22 - m00 - m11
    k[:, 3, 0], k[:, 3, 1], k[:, 3, 2] = m21 - m12, m02 - m20, m10 - m01
    k[:, 3, 3] = m00 + m11 + m22
    k /= 3.0
    w, v = np.linalg.eigh(k)
    q = v[np.arange(m.shape[0]), :, np.argmax(w, axis=1)][:, [3, 0, 1, 2]]  # (w, x, y, z)
    q[q[:, 0] < 0.0] *= -1.0
    return q[:, [1, 2, 3, 0]]


def build_animation(
    scene: RobotScene, root: meshcat.Visualizer, frames: Frames, fps: float = 30.0
) -> meshcat.animation.Animation:
    """A meshcat animation moving every drawn node of ``scene`` (under ``root``) through frames."""
    anim = meshcat.animation.Animation(default_framerate=fps)
    poses = [scene.transforms(q, eta)
             for q, eta in zip(frames.q, frames.eta, strict=True)]
    tfs = [tf for pose in poses for tf in pose.values()]
    quats = iter(_js_quaternions(np.array(tfs)) if tfs else ())
    for time_s, pose in zip(frames.times_s, poses, strict=True):
        with anim.at_frame(root, float(time_s * fps)) as frame:
            for path, tf in pose.items():  # meshcat's set_transform, the quaternions stacked
                node = frame[path]
                node.set_property("position", "vector3", list(tf[:3, 3]))
                node.set_property("quaternion", "quaternion", list(next(quats)))
    return anim
