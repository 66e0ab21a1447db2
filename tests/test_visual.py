"""The meshcat visualizer: geometry placement, deformed rods, playback, HTML export, CLI.

Fast and headless: scenes are recorded in memory (no meshcat server, no browser).
"""

from __future__ import annotations

import base64
import math
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from pinflex.cli.main import main
from pinflex.exceptions import ConfigError
from pinflex.results import SIMULATION_FORMAT
from pinflex.rigid.model import RobotModel
from pinflex.visual import (
    RobotScene,
    SceneRecorder,
    Viewer,
    boundary_mesh,
    colour_scale,
    delta_reachable,
    delta_viewer,
    delta_workspace,
    first_bending_mode,
    load_simulation,
    mode_frames,
    show_delta_mode,
    trajectory_frames,
)

PLACEMENT_M = 1e-12
"""Drawn positions against Pinocchio's placements [m]: same products in double precision."""

PENDULUM = """<?xml version="1.0"?>
<robot name="pendulum">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base"><visual><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.2 0.3"/></geometry>
    <material name="red"/></visual></link>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.4"/></geometry></visual>
    <visual><origin xyz="0.4 0 0"/><geometry><sphere radius="0.03"/></geometry></visual>
  </link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def scene(delta) -> RobotScene:
    """The reference Delta's scene, its flexible rods included."""
    return RobotScene(delta.robot, delta.flexible)


@pytest.fixture(scope="module")
def modes(delta):
    """The reference Delta's mechanical modes at the home pose."""
    return delta.modes(np.zeros(3))


def _random_eta(scene, seed=0, size=2e-3):
    return np.random.default_rng(seed).uniform(-size, size, scene.nf)


# ------------------------------------------------------------------ geometry
def test_visuals_come_from_the_urdf(scene, delta):
    """Primitives, colours, sizes and joint markers of the scene are the URDF's visuals."""
    kinds = {p.name: p.kind for p in scene.primitives}
    assert kinds == {
        "platform_0": "cylinder",
        **{f"rail_{i}_0": "cylinder" for i in (1, 2, 3)},
        **{f"slider_{i}_0": "box" for i in (1, 2, 3)},
    }  # the rods' rigid cylinders are replaced by deformable rods
    assert [r.name for r in scene.rods] == [fl.name for fl in delta.flexible.links]
    rod = scene.rods[0]
    assert rod.radius == pytest.approx(delta.params.rod_outer_diameter / 2, rel=1e-12)
    assert rod.rgba[:3] == pytest.approx((0.85, 0.45, 0.1), abs=1e-6)
    slider = next(p for p in scene.primitives if p.name == "slider_1_0")
    assert slider.size == pytest.approx((0.04, 0.07, 0.03))
    # joints: a universal joint per rod at the slider, and both sides of each loop closure
    names = {j.name for j in scene.joints}
    assert {f"rod_{i}{s}_u1" for i in (1, 2, 3) for s in "ab"} <= names
    assert not any(n.endswith("_u2") or n.startswith("platform_") for n in names)
    assert len(names) == 6 + 2 * 6


def test_geometry_placement_matches_pinocchio(scene, delta):
    """Every primitive's placement equals Pinocchio's geometry placement to PLACEMENT_M."""
    q = delta.configuration(np.array([0.03, -0.02, 0.01]))
    tfs = scene.transforms(q)
    model = delta.robot.model
    data = model.createData()
    geom = pin.buildGeomFromUrdfString(model, delta.robot.urdf_xml, pin.GeometryType.VISUAL)
    gdata = geom.createData()
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    for prim in scene.primitives:
        oMg = gdata.oMg[geom.getGeometryId(prim.name)]
        tf = tfs[f"visuals/{prim.name}"]
        np.testing.assert_allclose(tf[:3, 3], oMg.translation, atol=PLACEMENT_M)
        if prim.kind == "cylinder":  # meshcat's cylinder axis (+y) on the URDF axis (+z)
            np.testing.assert_allclose(tf[:3, 1], oMg.rotation[:, 2], atol=1e-12)
        else:
            np.testing.assert_allclose(tf[:3, :3], oMg.rotation, atol=1e-12)
    platform = tfs["visuals/platform_0"][:3, 3]
    np.testing.assert_allclose(platform, [0.03, -0.02, 0.01], atol=PLACEMENT_M)


def test_generic_urdf_without_flexible_links():
    """A pendulum URDF is drawn; its sphere moves on the closed-form circle to 1e-12 m."""
    scene = RobotScene(RobotModel(PENDULUM, source="pendulum"))
    assert [(p.name, p.kind) for p in scene.primitives] == [
        ("base_0", "box"), ("arm_0", "cylinder"), ("arm_1", "sphere")
    ]
    assert scene.primitives[0].rgba == (1.0, 0.0, 0.0, 1.0)
    assert [j.name for j in scene.joints] == ["hinge"] and scene.rods == []
    angle = 0.3
    tfs = scene.transforms(np.array([angle]))
    # rotation about +y by 0.3 rad carries the sphere at (0.4, 0, 0) to (0.4 cos, 0, -0.4 sin)
    np.testing.assert_allclose(
        tfs["visuals/arm_1"][:3, 3], [0.4 * math.cos(angle), 0, -0.4 * math.sin(angle)], atol=1e-12
    )


# ------------------------------------------------------------------ flexible rods
def test_rod_points_are_the_deformed_centreline(scene, delta):
    """Drawn rod points equal the frame placement of x plus the shape matrix times eta."""
    q = delta.configuration(np.array([0.02, 0.01, -0.03]))
    eta = _random_eta(scene)
    drawn = scene.rod_points(q, eta)
    model = delta.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    for fl in delta.flexible.links:
        oMf = data.oMf[fl.frame]
        xs = np.linspace(0.0, fl.body.spec.length, 33)
        expected = [
            oMf.act(np.array([x, 0.0, 0.0]) + fl.body.shape_matrix(x) @ eta[fl.eta]) for x in xs
        ]
        np.testing.assert_allclose(drawn[fl.name], expected, atol=PLACEMENT_M)


def test_pinned_rod_ends_stay_at_the_joints(scene, delta):
    """Deformed rods keep their ends on the slider and platform joints while bending between."""
    q = delta.configuration(np.array([-0.02, 0.03, 0.0]))
    eta = _random_eta(scene, seed=1, size=5e-3)
    drawn = scene.rod_points(q, eta)
    markers = dict(zip((j.name for j in scene.joints), scene.joint_positions(q, eta), strict=True))
    for rod in scene.rods:
        pts = drawn[rod.name]
        np.testing.assert_allclose(pts[0], markers[f"{rod.name}_u1"], atol=PLACEMENT_M)
        loop = f"loop_{rod.name[4:]}"
        np.testing.assert_allclose(pts[-1], markers[f"{loop}_1"], atol=PLACEMENT_M)
        # the closure holds: the rod's end is the platform's joint
        np.testing.assert_allclose(pts[-1], markers[f"{loop}_2"], atol=1e-12)
        assert np.max(np.linalg.norm(pts - pts[0] - (pts[-1] - pts[0]) * np.linspace(
            0, 1, len(pts))[:, None], axis=1)) > 1e-3  # and the rod does bend in between


def test_segments_follow_the_chords(scene, delta):
    """Each rod segment is centred on and aligned with its chord, with an orthonormal rotation."""
    q = delta.robot.q_reference
    eta = _random_eta(scene, seed=2, size=1e-2)
    tfs = scene.transforms(q, eta)
    for rod in scene.rods:
        pts = scene.rod_points(q, eta)[rod.name]
        for i in range(len(pts) - 1):
            tf = tfs[f"rods/{rod.name}/{i:03d}"]
            np.testing.assert_allclose(tf[:3, :3] @ tf[:3, :3].T, np.eye(3), atol=1e-12)
            np.testing.assert_allclose(tf[:3, 3], 0.5 * (pts[i] + pts[i + 1]), atol=PLACEMENT_M)
            chord = (pts[i + 1] - pts[i]) / np.linalg.norm(pts[i + 1] - pts[i])
            np.testing.assert_allclose(tf[:3, 1], chord, atol=1e-12)


def test_second_bending_mode_is_drawn_as_a_sine(scene):
    """The second bending mode is drawn as sqrt(2) sin(2 pi x / L) to 1e-12, with both signs."""
    rod = scene.rods[0]
    n = rod.link.body.spec.modes_per_plane
    eta = np.zeros(scene.nf)
    eta[rod.link.eta.start + 1] = 1e-3  # y2
    local = rod.local_points(eta)
    length = rod.link.body.spec.length
    expected = 1e-3 * math.sqrt(2.0) * np.sin(2 * np.pi * rod.stations / length)
    assert n == 2
    np.testing.assert_allclose(local[:, 1], expected, atol=1e-12)
    np.testing.assert_allclose(local[:, 0], rod.stations, atol=0)
    # enough points: two half-waves with 8+ points each, both signs drawn
    assert np.sum(local[:, 1] > 0.5e-3) >= 8 and np.sum(local[:, 1] < -0.5e-3) >= 8


def test_bending_strain_and_deflection(scene):
    """Strain and deflection of the first bending mode equal the closed-form sine to 1e-9."""
    rod = scene.rods[0]
    eta = np.zeros(scene.nf)
    eta[rod.link.eta.start] = 1e-3  # y1: w = sqrt(2) sin(pi x / L) eta
    length = rod.link.body.spec.length
    mid = 0.5 * (rod.stations[1:] + rod.stations[:-1])
    strain = rod.radius * math.sqrt(2.0) * (np.pi / length) ** 2 * np.sin(np.pi * mid / length)
    np.testing.assert_allclose(rod.bending_strain(eta), 1e-3 * strain, rtol=1e-9)
    np.testing.assert_allclose(
        rod.deflection(eta), 1e-3 * math.sqrt(2.0) * np.sin(np.pi * mid / length), rtol=1e-9
    )


def test_colour_scale():
    """The colour scale runs blue to red, clips above vmax and handles vmax = 0."""
    rgb = colour_scale(np.array([0.0, 0.5, 1.0, 2.0]), 1.0)
    assert rgb.shape == (4, 3)
    np.testing.assert_allclose(rgb[2], rgb[3])  # clipped above vmax
    assert rgb[0][2] > rgb[0][0] and rgb[2][0] > 0.8 > rgb[2][2] + 0.5  # blue low, red high
    assert np.all(colour_scale(np.ones(3), 0.0) == colour_scale(np.zeros(3), 1.0))


def test_bad_arguments(scene, delta):
    """Wrong q or eta shapes and too few rod points are refused with their messages."""
    with pytest.raises(ConfigError, match=r"q has shape \(3,\); the model takes 21"):
        scene.transforms(np.zeros(3))
    with pytest.raises(ConfigError, match="eta has shape .*24 finite modal coordinates"):
        scene.transforms(delta.robot.q_reference, np.zeros(5))
    with pytest.raises(ConfigError, match="rod_points = 2: a rod needs at least 3"):
        RobotScene(delta.robot, delta.flexible, rod_points=2)


# ------------------------------------------------------------------ playback
def test_mode_frames(scene, modes):
    """Mode frames close one cycle, flip sign at the half period and peak at the drawn size."""
    k = first_bending_mode(modes)
    assert k == 0 and "bending" in modes.labels[k]
    frames = mode_frames(scene, modes, k, peak_m=0.02, period_s=2.0, n_frames=24)
    assert len(frames) == 25 and frames.times_s[-1] == pytest.approx(2.0)
    np.testing.assert_allclose(frames.q[-1], frames.q[0], atol=1e-15)  # one closed cycle
    np.testing.assert_allclose(frames.eta[12] - modes.equilibrium.eta,
                               -(frames.eta[0] - modes.equilibrium.eta), atol=1e-15)
    rest = scene.rod_points(modes.equilibrium.q, modes.equilibrium.eta)
    peak = scene.rod_points(frames.q[0], frames.eta[0])
    moved = max(np.max(np.linalg.norm(peak[n] - rest[n], axis=1)) for n in rest)
    assert moved == pytest.approx(0.02, rel=0.02)  # the exaggeration is the drawn peak
    quarter = scene.rod_points(frames.q[6], frames.eta[6])  # cos(pi/2) = 0: back at rest
    for n in rest:
        np.testing.assert_allclose(quarter[n], rest[n], atol=1e-9)
    with pytest.raises(ConfigError, match="mode index 27 is out of range: the result has 27"):
        mode_frames(scene, modes, 27, 0.02)
    with pytest.raises(ConfigError, match="peak displacement -1 m must be > 0"):
        mode_frames(scene, modes, 0, -1)


def test_trajectory_frames_resample_in_real_time(delta):
    """Trajectory frames resample the samples at fps and speed, exactly at common times."""
    t = np.linspace(0.0, 0.5, 11)
    poses = np.column_stack([0.04 * t, np.zeros_like(t), -0.02 * t])
    q = np.array([delta.configuration(p) for p in poses])
    eta = np.outer(np.sin(2 * np.pi * t), np.ones(delta.flexible.nf)) * 1e-4
    frames = trajectory_frames(delta.robot.model, t, q, eta, speed=1.0, fps=30.0)
    assert len(frames) == 16 and frames.times_s[-1] == pytest.approx(0.5)
    np.testing.assert_allclose(frames.q[0], q[0])
    np.testing.assert_allclose(frames.q[-1], q[-1])
    # frame 3 at 0.1 s is sample 2 exactly
    np.testing.assert_allclose(frames.q[3], q[2], atol=1e-15)
    np.testing.assert_allclose(frames.eta[3], eta[2], atol=1e-15)
    slow = trajectory_frames(delta.robot.model, t, q, eta, speed=0.1, fps=30.0)
    assert slow.times_s[-1] == pytest.approx(5.0) and len(slow) == 151
    with pytest.raises(ConfigError, match="t must hold at least 2 finite, strictly increasing"):
        trajectory_frames(delta.robot.model, t[::-1], q, eta)
    with pytest.raises(ConfigError, match=r"q has shape \(11, 3\); expected \(11, 21\)"):
        trajectory_frames(delta.robot.model, t, q[:, :3], eta)
    with pytest.raises(ConfigError, match="the playback would have .* frames"):
        trajectory_frames(delta.robot.model, t, q, eta, speed=1e-4)


def _commands(html: str) -> list[dict]:
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_mode_animation_in_html_is_self_contained(delta, modes):
    """The exported HTML fetches nothing but data: URLs and ends with the animation."""
    viewer = delta_viewer(delta, decorations=False)
    _, k = show_delta_mode(viewer, delta, np.zeros(3), modes=modes, play=False)
    html = viewer.html()
    # offline: no resource is fetched from anywhere but inline data: URLs
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html, re.I)
    assert "<script src" not in html and "<link" not in html
    fetched = re.findall(r'fetch\("([a-z]+):', html)
    assert fetched and set(fetched) == {"data"}
    assert "MeshCat.Viewer" in html and len(html) < 8e6
    cmds = _commands(html)
    assert cmds[-1]["type"] == "set_animation"  # after every object it moves
    anim = cmds[-1]["animations"]
    rods = [a for a in anim if "/rods/" in a["path"]]
    assert len(rods) == 6 * 32 and len(anim) == len(viewer.scene.transforms(modes.equilibrium.q))
    keys = rods[0]["clip"]["tracks"][0]["keys"]
    assert len(keys) == 49
    first = np.array(keys[0]["value"])
    assert any(np.linalg.norm(np.array(kf["value"]) - first) > 1e-3 for kf in keys)
    assert cmds[-1]["options"]["play"] is False
    types = {c["type"] for c in cmds}
    assert types == {"set_object", "set_transform", "set_property", "set_animation"}


def test_workspace_boundary(delta):
    """The reachable test agrees with the inverse kinematics at 400 random points; the hull mesh."""
    reachable = delta_reachable(delta, margin_deg=0.0, stroke=(-10.0, 10.0))
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.08, -0.08, -0.1], [0.08, 0.08, 0.1], (400, 3))
    oracle = []
    for p in pts:
        try:
            delta.kinematics.inverse(p)
            oracle.append(True)
        except ValueError:
            oracle.append(False)
    assert np.array_equal(reachable(pts), oracle) and 50 < sum(oracle) < 350
    vertices, faces = delta_workspace(delta, n_azimuth=24, n_polar=12)
    assert vertices.shape == (2 + 24 * 11, 3) and faces.shape == (2 * 24 * 11, 3)
    assert faces.max() == len(vertices) - 1
    strict = delta_reachable(delta)
    centre = vertices.mean(axis=0)
    assert np.all(strict(centre + 0.98 * (vertices - centre)))
    assert np.mean(~strict(centre + 1.02 * (vertices - centre))) > 0.9
    with pytest.raises(ConfigError, match=r"workspace centre \[1.0, 0.0, 0.0\] m is not reach"):
        boundary_mesh(strict, np.array([1.0, 0.0, 0.0]), 0.5)


# ------------------------------------------------------------------ recorder
def test_recorder_keeps_the_latest_state():
    """The recorder keeps only the latest object per path and forgets deleted ones."""
    import meshcat
    import meshcat.geometry as mg

    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    vis["a"].set_object(mg.Box([1, 1, 1]))
    vis["a"].set_property("visible", False)
    vis["a"].set_object(mg.Sphere(1.0))  # replaces the object and forgets its properties
    vis["b"].set_transform(np.eye(4))
    vis["b"].delete()
    kinds = [umsgpack.unpackb(c)["type"] for c in rec.packed_commands()]
    assert kinds == ["set_object"] and rec.commands_sent == 5


def test_camera_target_is_the_page_centre(scene):
    """The page shifts the drawn world by -target and puts the camera at position - target.

    meshcat's orbit controls look at its scene's origin, so the target is the view's
    centre (the browser test measures the robot there); the scene's bounds include
    the primitives' own boxes (the linear Delta's rails: 0.6 m cylinders, whose
    centres span 0.14 m in z: the box spans 0.6 m).
    """
    viewer = Viewer(scene)
    position, target = np.array([1.0, 0.5, 0.2]), np.array([0.1, -0.2, -0.4])
    viewer.set_camera(position, target)
    cmds = _commands(viewer.html())
    moved = {c["path"]: np.asarray(c["matrix"])[12:15] for c in cmds
             if c["type"] == "set_transform" and c["path"] in ("/meshcat", "/Grid", "/Axes")}
    assert len(moved) == 3 and all(np.allclose(t, -target) for t in moved.values())
    camera = next(c["value"] for c in cmds if c["type"] == "set_property"
                  and c["path"] == "/Cameras/default/rotated/<object>")
    x, y, z = position - target
    assert np.allclose(camera, [x, z, -y])
    assert np.array_equal(viewer.camera_target_m, target)
    lower, upper = scene.bounds(scene.robot.q_reference)
    origins = np.array([tf[:3, 3] for tf in scene.transforms(scene.robot.q_reference).values()])
    assert np.all(lower <= origins.min(axis=0)) and np.all(upper >= origins.max(axis=0))
    assert upper[2] - lower[2] == pytest.approx(0.6, abs=1e-9)  # a rail's length


# ------------------------------------------------------------------ simulation files
def _write_simulation(path, delta, n=21, **override):
    t = np.linspace(0.0, 0.2, n)
    poses = np.column_stack([0.05 * np.sin(10 * t), 0.02 * t, -0.03 * t])
    q = np.array([delta.configuration(p) for p in poses])
    eta = 2e-4 * np.outer(np.sin(2 * np.pi * 20 * t), np.ones(delta.flexible.nf))
    data = {
        "format": np.array(SIMULATION_FORMAT),
        "t": t,
        "q": q,
        "eta": eta,
        "config_toml": np.array("[platform]\nmass = 0.25\n"),
        "slider_forces": np.zeros((n, 3)),
    }
    data.update(override)
    np.savez(path, **{k: v for k, v in data.items() if v is not None})
    return t, q, eta


def test_simulation_file_playback(tmp_path, delta, capsys):
    """A simulation file plays back with its colour scale and exaggerated rod deflection."""
    path = tmp_path / "run.npz"
    t, q, eta = _write_simulation(path, delta)
    sim = load_simulation(path)
    assert sim.delta.params.platform.mass == 0.25
    np.testing.assert_array_equal(sim.q, q)
    viewer = delta_viewer(sim.delta)
    frames = viewer.play(sim.t, sim.q, sim.eta, speed=1.0, fps=30.0, colour="deflection")
    assert len(frames) == 7 and viewer.colours.field == "deflection"
    peak = max(r.deflection(e).max() for r in viewer.scene.rods for e in frames.eta)
    assert viewer.colours.vmax == pytest.approx(peak, rel=1e-12) and 1e-4 < peak < 1e-3
    # an exaggerated playback draws the rods' deflection 1000 times larger
    tracks = {}
    for gain in (1.0, 1000.0):
        v = Viewer(viewer.scene)
        v.play(sim.t, sim.q, sim.eta, eta_gain=gain)
        anim = _commands(v.html())[-1]["animations"]
        tracks[gain] = np.array([[k["value"] for k in a["clip"]["tracks"][0]["keys"]]
                                 for a in anim if "/rods/" in a["path"]])
    # segment midpoints move by 999 (Phi(x_k) + Phi(x_k+1)) eta / 2 in the link frame
    bend = max(
        np.max(np.linalg.norm(0.5 * (r.shapes[1:] + r.shapes[:-1]) @ e[r.link.eta], axis=1))
        for r in viewer.scene.rods for e in frames.eta
    )
    diff = np.linalg.norm(tracks[1000.0] - tracks[1.0], axis=2)
    assert np.max(diff) == pytest.approx(999.0 * bend, rel=1e-9) and np.max(diff) > 0.05
    out = tmp_path / "run.html"
    status = main(["view", "--sim", str(path), "--html", str(out), "--speed", "0.5"])
    text = capsys.readouterr().out
    assert status == 0 and "0.2 s at speed 0.5, 13 frames" in text and out.stat().st_size > 1e5
    anim = _commands(out.read_text())[-1]
    assert anim["type"] == "set_animation" and anim["options"]["play"] is True


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"format": np.array("other-1")}, "has format 'other-1'; pinflex reads"),
        ({"eta": None}, "lacks the entry 'eta'"),
        ({"q": np.zeros((21, 4))}, r"q has shape \(21, 4\), expected \(21, 21\)"),
        ({"config_toml": np.array("[rod]\nmass = -1\n")}, "mass"),
    ],
)
def test_simulation_file_errors(tmp_path, delta, override, message):
    """Malformed simulation files are refused with their messages."""
    path = tmp_path / "bad.npz"
    _write_simulation(path, delta, **override)
    with pytest.raises(ConfigError, match=message):
        load_simulation(path)


# ------------------------------------------------------------------ command line
def test_view_command_writes_the_first_bending_mode(tmp_path, capsys):
    """`pinflex view --html` writes the first bending mode at 214.79 Hz with the workspace."""
    out = tmp_path / "mode.html"
    status = main(["view", "--html", str(out), "--color", "strain", "--workspace"])
    text = capsys.readouterr().out
    assert status == 0
    assert text.startswith("mode 1 of 27 at pose [0.0, 0.0, 0.0] m: 214.79") and "bending" in text
    assert "rod colours: strain 0 (dark blue) .." in text
    cmds = _commands(out.read_text())
    assert any(c["path"].endswith("/workspace") for c in cmds if c["type"] == "set_object")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--mode", "99"], "--mode 99: the robot has 27 modes at this pose; choose 1 .. 27"),
        (["--mode", "0"], "--mode 0: the robot has 27 modes"),
        (["--scale", "-0.01"], "--scale -0.01: it must be a number > 0"),
        (["--pose", "0", "-0.3", "0"], "rods of chain 1 cannot reach"),
        (["--sim", "missing.npz"], "missing.npz"),
    ],
)
def test_view_command_errors(tmp_path, capsys, argv, message):
    """Bad `pinflex view` arguments exit 2 with their message and write no file."""
    status = main(["view", "--html", str(tmp_path / "x.html"), *argv])
    err = capsys.readouterr().err
    assert status == 2 and message in err
    assert not (tmp_path / "x.html").exists()


def test_viewer_colour_field_error(scene):
    """An unknown rod colour field is refused, listing the valid ones."""
    viewer = Viewer(scene)
    with pytest.raises(ConfigError, match="colour field 'stress' is unknown; choose one of"):
        viewer.colour_rods("stress", np.zeros(scene.nf))


def test_live_server_receives_the_scene_and_stops(scene):
    """A served viewer forwards the scene to the meshcat server and stops it on close."""
    viewer = Viewer.serve(scene)
    try:
        proc = viewer.live.window.server_proc
        assert viewer.url.startswith("http://127.0.0.1:") and proc.poll() is None
        viewer.show(scene.robot.q_reference)  # forwarded to the server: it answers every command
        html = viewer.live.static_html()  # the server's own export holds the same scene
        assert html.count("data:application/octet-binary;base64,") == len(
            viewer.recorder.packed_commands()
        )
    finally:
        viewer.close()
    assert proc.poll() is not None


def test_notebook_cell_is_an_offline_iframe(scene):
    """The notebook cell is an iframe holding the scene inline."""
    cell = Viewer(scene).notebook(height_px=300)
    assert cell.data.startswith('<div><iframe srcdoc="') and "height: 300px" in cell.data
    assert "&quot;data:application/octet-binary;base64," in cell.data
