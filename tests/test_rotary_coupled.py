"""The rotary Delta through the generic pipeline: coupled system, the URDF path, the CLI.

- The rotary Delta's URDF written by ``pinflex urdf`` and loaded through
  ``[robot] urdf = ...`` is the same robot: mechanical modes, coupled modes and
  FRFs to 1e-9 relative (of the response's scale over 1 Hz - 2 kHz; closed-form
  assembly vs Newton assembly, the drive and
  control constants through the extension alone).
- Closed-loop stability at the default gains, and the lumped servo loops'
  bandwidths of the spec (velocity about 290 Hz, position about 23 Hz).
- The lumped (no-mechanics) load is the spec's J_load, seen at the motor as n^2 J_load.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import rotary_and_urdf

from pinflex.cli import main as cli_main
from pinflex.coupled.linearization import coupled_linear_model, coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import load_robot_file
from pinflex.robots import UrdfRobot, build_robot
from pinflex.rotary.robot import RotaryDelta
from pinflex.servo.loops import lumped_linear_model

POSES = ((0.0, 0.0, -0.55), (0.10, -0.05, -0.60), (-0.12, 0.08, -0.48))
FREQS = np.geomspace(1.0, 2000.0, 40)
SIGNALS = (("platform_force_z", "platform_z"), ("position_ref_1", "arm_1"),
           ("position_ref_2", "platform_x"), ("platform_force_x", "motor_current_3"))


def _cli(capsys, *argv):
    """Run the CLI on argv; return its exit status, stdout and stderr."""
    status = cli_main.main(list(argv))
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The rotary Delta's robot file (elastic rods) and a ``[robot] urdf`` file of its URDF."""
    return rotary_and_urdf(tmp_path_factory.mktemp("rotary"), '[rod]\naxial = "elastic"\n')


@pytest.fixture(scope="module")
def systems(files):
    """The coupled position-loop systems of the rotary kind and of its URDF robot."""
    rotary, generic = (build_robot(load_robot_file(f)) for f in files)
    assert isinstance(rotary, RotaryDelta) and isinstance(generic, UrdfRobot)
    return CoupledSystem(rotary, "position"), CoupledSystem(generic, "position")


def _rel(a, b) -> float:
    """Largest pointwise relative difference of a from b (equal shapes)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b) / np.abs(b)))


@pytest.mark.parametrize("pose", POSES)
def test_urdf_path_gives_the_same_robot(systems, pose) -> None:
    """The URDF robot is the kind's: mechanical and coupled modes, FRFs to 1e-9; A-D to 1e-12."""
    kind, generic = systems
    pose = np.array(pose)
    assert _rel(generic.robot.modes(pose).frequencies_hz, kind.robot.modes(pose).frequencies_hz)\
        <= 1e-9
    ck, cg = coupled_modes(kind, pose), coupled_modes(generic, pose)
    assert _rel(cg.frequencies_hz, ck.frequencies_hz) <= 1e-9
    np.testing.assert_allclose(cg.damping_ratios, ck.damping_ratios, rtol=1e-9, atol=1e-12)
    lk, lg = coupled_linear_model(kind, pose), coupled_linear_model(generic, pose)
    for name in "ABCD":  # the same state space, to round-off (measured ~1e-15 of each scale)
        mk, mg = getattr(lk, name), getattr(lg, name)
        assert np.max(np.abs(mg - mk)) <= 1e-12 * max(np.max(np.abs(mk)), 1e-300), name
    for inp, out in SIGNALS:
        gen_out = out.replace("arm_", "actuator_")
        # the modal formula: the Hessenberg solve's own round-off at this conditioning
        # (|A| ~ 2e7) is ~1e-8 near the cluster of rod modes (solve vs eig on one model)
        hk = lk.frequency_response(FREQS, inp, out, method="eig")
        hg = lg.frequency_response(FREQS, inp, gen_out, method="eig")
        # relative to the response's scale: at an antiresonance |H| -> 0 and round-off
        # dominates a pointwise relative error
        assert np.max(np.abs(hg - hk)) <= 1e-9 * np.max(np.abs(hk)), (inp, out)


def test_coupled_rotary_is_stable_at_default_gains(systems) -> None:
    """At the default gains every pole has Re < -0.1 1/s and the arm's DC gain is 1 to 1e-3."""
    cs = systems[0]
    assert cs.output_names[3:6] == ("arm_1", "arm_2", "arm_3")
    for pose in POSES:
        lm = coupled_linear_model(cs, np.array(pose))
        assert np.max(np.real(np.linalg.eigvals(lm.A))) < -0.1  # the axial modes: -0.29 1/s
        # the position loops hold the arms: unit static gain from reference to arm angle
        h = lm.frequency_response([1e-3], "position_ref_1", "arm_1")
        assert abs(h[0]) == pytest.approx(1.0, abs=1e-3)


def test_lumped_loops_of_the_spec() -> None:
    """The lumped load is n^2 J_load; the -3 dB bandwidths are the spec's 290 and 23 Hz to 3 %."""
    p = RotaryDeltaParameters()
    assert p.lumped_load_inertia == pytest.approx(0.04**2 * 1.35330e-2, rel=1e-5)
    f = np.geomspace(5.0, 1000.0, 2000)
    for loop, inp, out, expected in (("velocity", "speed_ref_1", "motor_speed_1", 290.0),
                                     ("position", "position_ref_1", "arm_1", 23.0)):
        h = np.abs(lumped_linear_model(p, loop, "arm").frequency_response(f, inp, out))
        bandwidth = f[np.argmax(h < 1.0 / np.sqrt(2.0))]
        assert bandwidth == pytest.approx(expected, rel=0.03)


def test_cli_on_the_rotary_delta(files, capsys) -> None:
    """ik/fk round-trip to 1e-12 m (kind) and 1e-10 m (URDF); statics, modes and frf run."""
    rotary, generic = (str(f) for f in files)
    status, out, err = _cli(capsys, "ik", "--config", rotary, "--pose", "0.1", "-0.05", "-0.6",
                            "--json")
    assert status == 0, err
    ik = json.loads(out)
    assert ik["arms"] == ik["actuators"] and len(ik["arms"]) == 3
    status, out, err = _cli(capsys, "fk", "--config", rotary, "--arms", *map(str, ik["arms"]),
                            "--json")
    assert status == 0, err
    assert np.max(np.abs(np.array(json.loads(out)["pose"]) - [0.1, -0.05, -0.6])) <= 1e-12
    status, out, err = _cli(capsys, "fk", "--config", generic, "--actuators",
                            *map(str, ik["arms"]), "--json")
    assert status == 0, err
    assert np.max(np.abs(np.array(json.loads(out)["pose"]) - [0.1, -0.05, -0.6])) <= 1e-10
    status, out, err = _cli(capsys, "statics", "--config", rotary, "--pose", "0", "0", "-0.55",
                            "--json")
    assert status == 0, err
    st = json.loads(out)
    assert st["arm_torques"] == st["actuator_forces"] and st["arm_torques"][0] < 0.0
    status, out, err = _cli(capsys, "modes", "--config", rotary, "--coupled", "--count", "4",
                            "--json")
    assert status == 0, err
    assert json.loads(out)["pose"] == [0.0, 0.0, -0.55]
    status, out, err = _cli(capsys, "frf", "--config", rotary, "--no-mechanics", "--input",
                            "position_ref_1", "--output", "arm_1", "--freqs", "1", "--json")
    assert status == 0, err


@pytest.mark.parametrize(("argv", "match"), [
    (("fk", "--sliders", "0.1", "0.1", "0.1"), "--sliders is for a robot whose actuators"),
    (("fk", "--actuators", "0.1", "0.1"), "--actuators takes 3 values"),
    (("ik", "--pose", "0", "0", "-1.2"), "chain 1 cannot reach"),
    (("frf", "--input", "position_ref_1", "--output", "slider_1", "--freqs", "1"),
     "unknown output 'slider_1'"),
    (("calibrate", "--target-hz", "150", "--free", "slider.mass", "--out", "c.toml"),
     "free parameter 'slider.mass': must be a key of this rotary_delta robot file"),
])
def test_cli_bad_input_on_the_rotary_delta(files, capsys, argv, match) -> None:
    """An option wrong for the rotary Delta exits 2 with no output, naming the rule."""
    status, out, err = _cli(capsys, argv[0], "--config", str(files[0]), *argv[1:])
    assert status == 2 and out == ""
    assert match in err


def test_cli_map_and_sweep_on_the_rotary_delta(files, capsys, tmp_path) -> None:
    """`map` gives the rotary Delta's default z range; a `sweep` of elbow.mass moves f1."""
    rotary = str(files[0])
    status, out, err = _cli(capsys, "map", "--config", rotary, "--grid", "1", "1", "2",
                            "--modes", "2", "--out", str(tmp_path / "m.parquet"), "--no-figure",
                            "--workers", "1", "--no-progress", "--json")
    assert status == 0, err
    summary = json.loads(out)
    assert summary["reachable"] == 2
    np.testing.assert_allclose(summary["bounds"][2], [-0.675, -0.425], rtol=1e-12)
    status, out, err = _cli(capsys, "sweep", "--config", rotary, "--set", "elbow.mass", "0.05",
                            "0.07", "--modes", "1", "--out", str(tmp_path / "s.parquet"),
                            "--workers", "1", "--no-progress", "--json")
    assert status == 0, err
    f1 = json.loads(out)["f1_hz"]
    assert f1["min"] < f1["max"]  # a heavier yoke lowers the first mode


def test_cli_sweep_and_montecarlo_on_a_urdf_robot(files, capsys, tmp_path) -> None:
    """A ``[robot] urdf`` robot's sweep and montecarlo give its kind's frequencies to 1e-9.

    It varies its [drive]/[control] overrides: the same frequencies as the rotary kind it
    was written from, for the same values and the same seeded draws.
    """
    import pyarrow.parquet as pq

    runs = {
        "sweep": ("--set", "drive.gear_stiffness", "2e4", "4e4"),
        "montecarlo": ("--dist", "drive.rotor_inertia", "uniform", "1e-4", "2e-4",
                       "--draws", "2", "--seed", "3"),
    }
    for command, argv in runs.items():
        tables = []
        for n, config in enumerate(files):
            out = tmp_path / f"{command}{n}.parquet"
            status, _, err = _cli(capsys, command, "--config", str(config), *argv, "--modes",
                                  "3", "--out", str(out), "--workers", "1", "--no-progress",
                                  "--json")
            assert status == 0, err
            tables.append(pq.read_table(out).to_pandas())
        kind, generic = tables
        assert len(generic) == 2 and generic["reachable"].all()
        f = [f"f{i}" for i in (1, 2, 3)]
        np.testing.assert_allclose(generic[f].to_numpy(), kind[f].to_numpy(), rtol=1e-9)
        assert not np.allclose(generic[f].to_numpy()[0], generic[f].to_numpy()[1])


def test_cli_bad_input_on_a_urdf_robot(files, capsys) -> None:
    """What a ``[robot] urdf`` robot lacks (kind, box, key, prismatic joint) exits 2 saying so."""
    status, _, err = _cli(capsys, "frf", "--config", str(files[1]), "--no-mechanics", "--input",
                          "position_ref_1", "--output", "actuator_1", "--freqs", "1")
    assert status == 2 and "--no-mechanics needs a robot kind" in err
    status, _, err = _cli(capsys, "ik", "--config", str(files[1]), "--pose", "0", "0", "-1.5")
    assert status == 2 and "cannot be assembled from the reference configuration" in err
    status, _, err = _cli(capsys, "map", "--config", str(files[1]), "--grid", "1", "1", "1",
                          "--out", "m.parquet")
    assert status == 2 and "no default workspace box" in err
    status, _, err = _cli(capsys, "sweep", "--config", str(files[1]), "--set", "rod.mass", "1",
                          "--out", "s.parquet")
    assert status == 2 and "unknown key 'rod.mass': the keys of this urdf robot" in err
    status, _, err = _cli(capsys, "sweep", "--config", str(files[1]), "--set",
                          "drive.transmission", "0.03", "--out", "s.parquet")
    assert status == 2 and "has no actuator on a prismatic joint" in err
    status, _, err = _cli(capsys, "montecarlo", "--config", str(files[1]), "--dist",
                          "elbow.mass", "normal", "0.06", "0.001", "--draws", "2", "--out",
                          "m.parquet")
    assert status == 2 and "unknown key 'elbow.mass'" in err


def test_rk4_free_vibration_matches_the_linear_model() -> None:
    """The nonlinear RK4 simulation's platform-z free vibration: the linear model's to 0.1 %."""
    from pinflex.coupled.free_vibration import free_vibration

    cs = CoupledSystem(RotaryDelta(), "position", baumgarte_rate=500.0)
    fv = free_vibration(cs, cs.operating_point(np.array(POSES[0])), method="rk4")
    assert abs(fv.simulated_hz / fv.linear_hz - 1.0) <= 1e-3
    assert float(np.max(fv.result.loop_residual)) <= 1e-9


CUBE_STL = "solid cube\n" + "".join(
    "facet normal 0 0 0\n outer loop\n" + "".join(f"  vertex {x} {y} {z}\n" for x, y, z in tri)
    + " endloop\nendfacet\n"
    for tri in (((0, 0, 0), (1, 0, 0), (0, 1, 0)), ((0, 0, 0), (0, 0, 1), (1, 0, 0)))
) + "endsolid cube\n"


def test_view_any_robot_with_its_package_meshes(files, tmp_path, capsys) -> None:
    """A URDF robot's own meshes: ``package://`` resolved by ``robot.package_dirs``."""
    from pinflex.robots import load_robot
    from pinflex.visual.scene import RobotScene

    meshes = tmp_path / "pkg" / "demo" / "meshes"
    meshes.mkdir(parents=True)
    (meshes / "cube.stl").write_text(CUBE_STL)
    text = (files[0].parent / "rotary.urdf").read_text()
    visual = ('<visual name="logo"><geometry><mesh filename="package://demo/meshes/cube.stl" '
              'scale="0.02 0.02 0.02"/></geometry></visual>')
    text = text.replace('<link name="platform">', f'<link name="platform">{visual}', 1)
    (tmp_path / "robot.urdf").write_text(text)
    config = tmp_path / "robot.toml"
    config.write_text('[robot]\nurdf = "robot.urdf"\npackage_dirs = ["pkg"]\n')
    robot = load_robot(config)
    mesh = RobotScene(robot.robot).meshes
    assert len(mesh) == 1 and Path(mesh[0].path).resolve() == (meshes / "cube.stl").resolve()
    np.testing.assert_allclose(np.diag(mesh[0].offset)[:3], 0.02)
    status, out, err = _cli(capsys, "view", "--config", str(config), "--static", "--html",
                            str(tmp_path / "v.html"))
    assert status == 0, err
    assert "static equilibrium at pose [0.0, 0.0, -0.55] m" in out
    status, _, err = _cli(capsys, "view", "--config", str(config), "--workspace", "--html",
                          str(tmp_path / "w.html"))
    assert status == 2 and "a [robot] urdf robot has none" in err
