"""The viewer on the rotary Delta: its workspace surface, modes, equilibria and simulations.

The workspace rule (``pinflex.visual.workspace.rotary_reachable``, vectorised) is
checked against the rotary closed-form inverse kinematics point by point, and
its drawn surface holds the standard pick-and-place cycle. The command line
draws the rigid- and flexible-arm robots; the arms' bending with the rods
following is checked in tests/test_rotary_flexible_arms.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from pinflex.cli import main as cli_main
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.flexible.robot import ParallelRobot
from pinflex.motion.trajectories import PickAndPlace
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rotary.kinematics import RotaryDeltaKinematics
from pinflex.rotary.robot import RotaryDelta
from pinflex.visual import load_simulation, robot_workspace, rotary_reachable
from pinflex.visual.scene import RobotScene

PARAMS = RotaryDeltaParameters()


@pytest.fixture(scope="module")
def rotary() -> RotaryDelta:
    """The rotary Delta of the spec, rigid arms."""
    return RotaryDelta(PARAMS)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Robot files: rigid and flexible arms."""
    d = tmp_path_factory.mktemp("view")
    rigid, flexible = d / "rigid.toml", d / "flexible.toml"
    rigid.write_text('[robot]\nkind = "rotary_delta"\n')
    flexible.write_text('[robot]\nkind = "rotary_delta"\n[arm]\nflexible = true\n')
    return rigid, flexible


def _cli(capsys, *argv):
    status = cli_main.main([str(a) for a in argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def test_reach_rule_is_the_closed_form_inverse_kinematics() -> None:
    """Without margin the rule reaches exactly where the closed form does (below the base)."""
    rng = np.random.default_rng(5)
    points = rng.uniform([-0.5, -0.5, -0.85], [0.5, 0.5, -0.3], (600, 3))
    kin = RotaryDeltaKinematics(PARAMS)
    oracle = []
    for p in points:
        try:
            kin.inverse(p)
            oracle.append(True)
        except UnreachablePoseError:
            oracle.append(False)
    assert np.array_equal(rotary_reachable(PARAMS, 0.0)(points), oracle)
    assert 150 < sum(oracle) < 450
    strict = rotary_reachable(PARAMS, 10.0)(points)
    assert not np.any(strict & ~np.array(oracle)) and strict.sum() < sum(oracle)
    with pytest.raises(ConfigError, match="margin"):
        rotary_reachable(PARAMS, 90.0)


def test_workspace_surface_holds_the_standard_cycle(rotary) -> None:
    """The drawn boundary: inside at 98 %, outside at 102 %, the pick-and-place cycle within."""
    vertices, faces = robot_workspace(rotary, n_azimuth=24, n_polar=12)
    assert vertices.shape == (2 + 24 * 11, 3) and faces.max() == len(vertices) - 1
    rule = rotary_reachable(PARAMS)
    home = PARAMS.home_pose
    assert np.all(rule(home + 0.98 * (vertices - home)))
    assert np.mean(~rule(home + 1.02 * (vertices - home))) > 0.9
    cycle = PickAndPlace(rotary).sample(np.linspace(0.0, 0.5, 101))[0]
    assert np.all(rule(cycle))
    reach = np.max(np.linalg.norm(vertices - home, axis=1))
    assert 0.3 < reach < PARAMS.geometry.arm_length + PARAMS.geometry.rod_length
    with pytest.raises(ConfigError, match=r"a \[robot\] urdf robot has none"):
        robot_workspace(ParallelRobot(rotary.robot))


def test_scene_draws_no_spurious_meshes(rotary, caplog) -> None:
    """Pinocchio names a primitive's mesh path 'CYLINDER': drawn as a primitive, no warning."""
    scene = RobotScene(rotary.robot, rotary.flexible)
    assert not scene.meshes and "mesh" not in caplog.text
    names = {p.name for p in scene.primitives}
    assert {"base_0", "arm_1_0", "platform_0"} <= names


@pytest.mark.parametrize("which", [0, 1], ids=["rigid", "flexible"])
def test_view_command_on_the_rotary_delta(files, tmp_path, capsys, which) -> None:
    """Mode, static equilibrium with the workspace, and a simulation, rigid and flexible arms."""
    config = files[which]
    html = tmp_path / "v.html"
    status, out, err = _cli(capsys, "view", "--config", config, "--mode", "1", "--html", html)
    assert status == 0, err
    assert "mode 1 of" in out and html.stat().st_size > 10_000
    status, out, err = _cli(capsys, "view", "--config", config, "--static", "--workspace",
                            "--pose", "0.1", "-0.05", "-0.6", "--html", html)
    assert status == 0, err
    assert "static equilibrium at pose [0.1, -0.05, -0.6] m" in out
    sim = tmp_path / "s.npz"
    status, _, err = _cli(capsys, "simulate", "--config", config, "--trajectory",
                          "pick_and_place", "--duration", "0.001", "--method", "rk4",
                          "--out", sim)
    assert status == 0, err
    status, out, err = _cli(capsys, "view", "--config", config, "--sim", sim, "--html", html)
    assert status == 0, err
    assert f"simulation {sim}" in out
    loaded = load_simulation(sim)
    scene = RobotScene(loaded.delta.robot, loaded.delta.flexible)
    drawn = scene.rod_points(loaded.q[-1], loaded.eta[-1])
    assert ("arm_1" in drawn) == bool(which)  # flexible arms are drawn as bending links
