"""The exported viewer page in a real browser: Debian's headless Chromium, offline.

Two pages of the reference robot are rendered to PNG: the rest pose, and the
first rod-bending mode, an animation that starts at its peak over static
transforms of the rest pose (so the peak shows only if meshcat's animation
runs in the page). The checks: the
frame is not blank, the rods' colour lies where the camera projection of the
model's rod centrelines says (and nowhere else), and the mode's frame differs
from the rest pose's by the drawn bending. A third page, the rotary Delta with
flexible arms at the peak of an arm-bending mode: the arms' blue lies on their
bent centrelines (within their drawn radius and 3 px; a fifth of it farther off the
unbent ones), and the rods' orange on theirs. On both robots' pages the camera
frames the robot: its pixels centred and filling the frame (the camera looks at its
bounding box's centre).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from PIL import Image

from pinflex.delta.robot import Delta
from pinflex.params import DeltaParameters
from pinflex.visual import delta_viewer, mode_frames, screenshot, show_delta_mode
from pinflex.visual.browser import find_chromium
from pinflex.visual.delta_view import PEAK_FRACTION

pytestmark = pytest.mark.skipif(
    find_chromium() is None,
    reason="Chromium is not on PATH nor in PINFLEX_CHROMIUM (.ci/run installs it)",
)

WIDTH, HEIGHT = 800, 600
"""Viewport [px]."""

FOV_DEG = 75.0
"""meshcat's default camera: vertical field of view [deg], z up."""

ROD_LENGTH = DeltaParameters().geometry.rod_length
"""Length of the reference robot's rods [m]."""

NEAR_PX = 3.0
"""A rod pixel is 'where the model says' within this distance of a projected centreline [px]
(rods are 3-4 px wide; anti-aliasing and rounding add a pixel)."""


def project(points: np.ndarray, camera: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Pixel coordinates (u right, v down) of world points [m] in meshcat's default camera."""
    forward = (target - camera) / np.linalg.norm(target - camera)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.atleast_2d(points) - camera
    depth = d @ forward
    t = math.tan(math.radians(FOV_DEG) / 2.0)
    x = (d @ right) / (depth * t * WIDTH / HEIGHT)
    y = (d @ up) / (depth * t)
    return np.column_stack([(x + 1.0) / 2.0 * WIDTH, (1.0 - y) / 2.0 * HEIGHT])


def rod_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the rods' orange (r > 1.5 g > 2.25 b, lit or shaded); no other part is orange."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 80) & (r > 1.5 * g) & (g > 1.5 * b)


def centreline_pixels(viewer, q, eta) -> dict[str, np.ndarray]:
    """Projected rod centrelines, densely resampled (about one point per pixel)."""
    out = {}
    for name, pts in viewer.scene.rod_points(q, eta).items():
        s = np.linspace(0.0, 1.0, 400)
        k = np.linspace(0.0, 1.0, len(pts))
        dense = np.column_stack([np.interp(s, k, pts[:, i]) for i in range(3)])
        out[name] = project(dense, viewer.camera_position_m, viewer.camera_target_m)
    return out


def distance_to(pixels: np.ndarray, lines: dict[str, np.ndarray]) -> np.ndarray:
    """Distance of each pixel (v, u) to the nearest projected centreline point [px]."""
    pts = np.vstack(list(lines.values()))
    uv = pixels[:, ::-1].astype(float)
    return np.min(np.linalg.norm(uv[:, None, :] - pts[None, :, :], axis=2), axis=1)


def rods_found(mask: np.ndarray, lines: dict[str, np.ndarray]) -> dict[str, float]:
    """Per rod: fraction of centreline samples with a rod pixel within NEAR_PX."""
    ys, xs = np.nonzero(mask)
    pix = np.column_stack([xs, ys]).astype(float)
    out = {}
    for name, uv in lines.items():
        sample = uv[::10]
        d = np.min(np.linalg.norm(sample[:, None, :] - pix[None, :, :], axis=2), axis=1)
        out[name] = float(np.mean(d <= NEAR_PX))
    return out


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Pages, their screenshots and the drawn (q, eta) the rods must match."""
    delta = Delta()
    folder = tmp_path_factory.mktemp("browser")
    rest = delta_viewer(delta, decorations=False)
    animated = delta_viewer(delta, decorations=False)
    # a cycle of 1000 s: over the page's first seconds the animation stays at its peak
    # (cos < 0.9995 only after 10 s); the static transforms are the rest pose, so the
    # peak shows only if meshcat's animation runs in the page
    modes, k = show_delta_mode(animated, delta, period_s=1000.0)
    eq = modes.equilibrium
    animated.show(eq.q, eq.eta)
    peak = mode_frames(animated.scene, modes, k, peak_m=PEAK_FRACTION * ROD_LENGTH)
    pages = {
        "rest": (rest, delta.robot.q_reference, np.zeros(delta.flexible.nf)),
        "mode": (animated, peak.q[0], peak.eta[0]),
    }
    images, seconds = {}, {}
    for name, (viewer, _, _) in pages.items():
        html = viewer.write_html(folder / f"{name}.html")
        start = time.perf_counter()
        png = screenshot(html, folder / f"{name}.png", WIDTH, HEIGHT, budget_ms=2000)
        seconds[name] = time.perf_counter() - start
        images[name] = np.asarray(Image.open(png).convert("RGB")).astype(float)
    return pages, images, seconds


def test_frame_is_not_blank(shots):
    """Each browser screenshot is sized, at least 3 % drawn and of 8 or more colour classes."""
    _, images, _ = shots
    for name, img in images.items():
        assert img.shape == (HEIGHT, WIDTH, 3)
        drawn = np.any(img < 235, axis=2)  # the background is white without decorations
        assert drawn.mean() > 0.03, f"{name}: only {drawn.mean():.2%} of the frame is drawn"
        colours = np.unique((img[drawn] // 32).astype(int), axis=0)
        assert len(colours) >= 8, f"{name}: {len(colours)} colour classes"


@pytest.mark.parametrize("name", ["rest", "mode"])
def test_rods_are_where_the_model_says(shots, name):
    """Over 97 % of the rod pixels lie within NEAR_PX of the model's projected rods."""
    pages, images, _ = shots
    viewer, q, eta = pages[name]
    mask = rod_mask(images[name])
    lines = centreline_pixels(viewer, q, eta)
    assert mask.sum() > 600, f"{name}: {mask.sum()} rod pixels"
    near = distance_to(np.argwhere(mask), lines) <= NEAR_PX
    assert near.mean() > 0.97, f"{name}: {near.mean():.1%} of rod pixels near the model's rods"
    found = rods_found(mask, lines)
    assert min(found.values()) > 0.6 and np.mean(list(found.values())) > 0.8, found


def test_mode_frame_differs_from_rest(shots):
    """The mode frame differs from rest and its rods lie off the rest rods."""
    pages, images, _ = shots
    rest, mode = images["rest"], images["mode"]
    changed = np.any(np.abs(mode - rest) > 40, axis=2)
    assert changed.sum() > 500, f"{changed.sum()} pixels changed"
    # the mode's rod pixels are off the rest pose's rods: the rods visibly bend
    viewer, q, eta = pages["rest"]
    rest_lines = centreline_pixels(viewer, q, eta)
    mode_rods = np.argwhere(rod_mask(mode))
    off = distance_to(mode_rods, rest_lines) > NEAR_PX
    assert off.mean() > 0.2, f"{off.mean():.1%} of the mode's rod pixels are off the rest rods"


def arm_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the rotary Delta's arms' blue (b > 1.5 r, b > 1.2 g; not the white page)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b > 80) & (b > 1.5 * r) & (b > 1.2 * g)


@pytest.fixture(scope="module")
def rotary_shot(tmp_path_factory):
    """The rotary Delta with flexible arms at the peak of its first arm-bending mode."""
    from pinflex.params_rotary import RotaryDeltaParameters
    from pinflex.rotary.robot import RotaryDelta

    robot = RotaryDelta(RotaryDeltaParameters().with_values(**{"arm.flexible": True}))
    viewer = delta_viewer(robot, decorations=False)
    modes = robot.modes(robot.home_pose)
    k = next(i for i, shares in enumerate(modes.energy_shares)
             if sum(v for key, v in shares.items() if key.startswith("arm")) > 0.5)
    show_delta_mode(viewer, robot, robot.home_pose, k, period_s=1000.0, modes=modes)
    viewer.show(modes.equilibrium.q, modes.equilibrium.eta)
    lengths = [fl.body.spec.length for fl in robot.flexible.links]
    peak = mode_frames(viewer.scene, modes, k, peak_m=PEAK_FRACTION * max(lengths))
    folder = tmp_path_factory.mktemp("rotary_browser")
    png = screenshot(viewer.write_html(folder / "arms.html"), folder / "arms.png", WIDTH,
                     HEIGHT, budget_ms=2000)
    image = np.asarray(Image.open(png).convert("RGB")).astype(float)
    return viewer, peak.q[0], peak.eta[0], modes.equilibrium, image


def radius_px(viewer, q, eta, prefix: str) -> float:
    """Largest drawn radius [px] of the flexible links named ``prefix...``, nearest the camera."""
    camera, target = viewer.camera_position_m, viewer.camera_target_m
    forward = (target - camera) / np.linalg.norm(target - camera)
    focal = HEIGHT / 2.0 / math.tan(math.radians(FOV_DEG) / 2.0)  # [px]
    points = viewer.scene.rod_points(q, eta)
    return max(rod.radius * focal / float(np.min((points[rod.name] - camera) @ forward))
               for rod in viewer.scene.rods if rod.name.startswith(prefix))


def test_rotary_arms_bend_in_the_browser_and_the_rods_follow(rotary_shot):
    """The arms bend on the page where the model says, and the rods follow.

    The arms' blue lies on their bent centrelines, off the unbent ones; the rods' orange
    on theirs (their roots carried by the bent arms' yokes).
    """
    viewer, q, eta, rest, img = rotary_shot
    lines = centreline_pixels(viewer, q, eta)
    arms = {n: uv for n, uv in lines.items() if n.startswith("arm")}
    rods = {n: uv for n, uv in lines.items() if n.startswith("rod")}
    assert len(arms) == 3 and len(rods) == 6
    blue, orange = arm_mask(img), rod_mask(img)
    assert blue.sum() > 300 and orange.sum() > 300, (blue.sum(), orange.sum())
    wide = NEAR_PX + radius_px(viewer, q, eta, "arm")  # the arms are thicker
    near = distance_to(np.argwhere(blue), arms) <= wide
    assert near.mean() > 0.9, f"{near.mean():.1%} of arm pixels near the bent arms"
    assert min(rods_found(orange, rods).values()) > 0.6
    unbent = {n: uv for n, uv in centreline_pixels(viewer, rest.q, rest.eta).items()
              if n.startswith("arm")}
    sway = [np.max(np.linalg.norm(arms[n] - unbent[n], axis=1)) for n in arms]
    assert max(sway) > 5.0  # the drawn bending is visible: pixels, not sub-pixel
    off = distance_to(np.argwhere(blue), unbent) > wide
    assert off.mean() > 0.2, f"{off.mean():.1%} of arm pixels off the unbent arms"


CONTROLS_PX = (250, 24)
"""meshcat's "Open Controls" bar at the page's top right (width, height) [px]."""


@pytest.mark.parametrize("kind", ["linear", "rotary"])
def test_camera_frames_the_robot(shots, rotary_shot, kind):
    """The robot's pixels are centred in the frame (15 %), fill it (45 %) and are not cut."""
    img = shots[1]["rest"] if kind == "linear" else rotary_shot[4]
    drawn = np.any(img < 235, axis=2)
    drawn[: CONTROLS_PX[1], -CONTROLS_PX[0] :] = False
    ys, xs = np.nonzero(drawn)
    centre = np.array([(xs.min() + xs.max()) / 2 / WIDTH, (ys.min() + ys.max()) / 2 / HEIGHT])
    size = np.array([(xs.max() - xs.min()) / WIDTH, (ys.max() - ys.min()) / HEIGHT])
    assert np.all(np.abs(centre - 0.5) <= 0.15), f"{kind}: centre at {centre} of the frame"
    assert size.max() >= 0.45, f"{kind}: the robot spans only {size} of the frame"
    assert xs.min() > 0 and ys.min() > 0 and xs.max() < WIDTH - 1 and ys.max() < HEIGHT - 1
