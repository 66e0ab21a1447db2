"""Pick-and-place on any robot, and the rotary Delta's nonlinear pick-and-place simulation.

- The cycle of a robot without the linear Delta's rod rule is scaled and checked
  through the robot's own reach; the rotary Delta's standard cycle is the full
  25/305/25 mm one about its home pose; a robot without a standard cycle needs
  explicit pick and place points. The linear Delta's cycle is the same from its
  robot file and from the robot.
- The nonlinear simulation (RK4) of a pick-and-place cycle of the rotary Delta,
  rigid arms (compiled) and flexible arms: the loops stay closed to 1e-9 m over
  the cycle, and the free response after the move is the linear model's response
  from the same state (``expm(A t)`` at the cycle's end pose, computed here) to
  0.1 % of its amplitude. What is left between them is the mechanism's
  nonlinearity (mostly the quadratic coupling of the residual x motion into z):
  it halves when the move, and so its residual amplitude, halves (measured:
  rigid arms 5.2e-4 at scale 0.05 and 2.5e-4 at 0.025 of a 0.1 s cycle; flexible
  arms 9.6e-4 at scale 0.01 and 4.8e-4 at 0.005 of a 0.04 s cycle). The standard
  0.5 s cycle, full size: rigid arms 5.4e-4 (tested here), flexible arms 5.9e-4
  with loops closed to 2.6e-14 m (compiled; not run here: 0.5 s of simulated time
  takes ~14 s on a loaded machine).
- Once the servo's creep has died out (0.1 s after the standard cycle), the
  vibration left is the structure's: its dominant mode on each platform axis,
  fitted to the simulated motion, has the linear model's frequency to 0.1 %
  (measured <= 7.7e-7 with rigid arms).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from pinflex.cli import main as cli_main
from pinflex.coupled.linearization import coupled_linear_model, manifold_basis
from pinflex.coupled.simulate import reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.flexible.robot import ParallelRobot
from pinflex.motion.trajectories import PickAndPlace, by_name
from pinflex.params import DeltaParameters
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rotary.kinematics import RotaryDeltaKinematics
from pinflex.rotary.robot import RotaryDelta

LOOPS_M = 1e-9
"""The issue's loop closure over the cycle [m] (measured 6.6e-12 rigid, 7.8e-16 flexible)."""

FREE_RESPONSE_REL = 1e-3
"""Free response after the move: nonlinear vs linear, of the response's largest amplitude
(the 0.1 % target; measured 5.4e-4 with rigid arms, 4.8e-4 with flexible arms)."""

VIBRATION_REL = 1e-3
"""The structure's free vibration after the cycle: fitted vs linear frequency (the 0.1 %
target; measured 1.9e-7 in x, 2.7e-7 in y, 7.7e-7 in z with rigid arms)."""

FLEXIBLE = RotaryDeltaParameters().with_values(**{"arm.flexible": True})


@pytest.fixture(scope="module")
def rotary() -> RotaryDelta:
    """The rotary Delta of the spec, rigid arms."""
    return RotaryDelta()


def _reachable(params: RotaryDeltaParameters, points: np.ndarray) -> bool:
    """Whether the rotary closed-form inverse kinematics reaches every point."""
    kin = RotaryDeltaKinematics(params)
    try:
        for p in points:
            kin.inverse(p)
    except UnreachablePoseError:
        return False
    return True


def test_the_rotary_delta_takes_the_full_standard_cycle_about_its_home_pose(rotary) -> None:
    """Scale 1 about the home pose; the arm angles along it are the closed form's."""
    pp = PickAndPlace(rotary)
    home = RotaryDeltaParameters().home_pose
    assert pp.scale == 1.0 and pp.min_rod_height is None
    assert np.allclose(pp.corners, home + np.array(
        [[-0.1525, 0, 0], [-0.1525, 0, 0.025], [0.1525, 0, 0.025], [0.1525, 0, 0]]),
        rtol=0, atol=1e-15)
    assert np.array_equal(pp.sample(0.0)[0], pp.corners[0])
    arms = pp.actuators(np.linspace(0.0, pp.duration, 7), rotary)[0]
    kin = RotaryDeltaKinematics(RotaryDeltaParameters())
    poses = pp.sample(np.linspace(0.0, pp.duration, 7))[0]
    assert np.allclose(arms, [kin.inverse(p) for p in poses], rtol=0, atol=1e-15)


def test_a_large_clearance_scales_the_cycle_to_the_reach_of_the_closed_form(rotary) -> None:
    """The scale found through the robot is where the rotary closed form stops reaching."""
    margin = 0.15
    pp = PickAndPlace(rotary, margin=margin)
    assert 0.5 < pp.scale < 1.0
    centre = RotaryDeltaParameters().home_pose

    def grown(k: float) -> np.ndarray:  # the rectangle's corners, grown by the clearance
        half, top = 0.5 * k * 0.305 + margin, k * 0.025 + margin
        return centre + np.array([[-half, 0, -margin], [half, 0, -margin], [half, 0, top],
                                  [-half, 0, top]])

    params = RotaryDeltaParameters()
    assert _reachable(params, grown(pp.scale))
    assert not _reachable(params, grown(pp.scale * (1.0 + 1e-6)))


def test_a_cycle_outside_the_reach_is_refused_naming_the_time_and_the_chain(rotary) -> None:
    """Below the reach, or a clearance no scale meets: refused, naming the culprit."""
    with pytest.raises(UnreachablePoseError, match=r"leaves the workspace .*chain") as err:
        PickAndPlace(rotary, z0=-0.79, scale=1.0)
    assert err.value.chain in (1, 2, 3)
    with pytest.raises(ConfigError, match=r"margin = 0\.3: no scale"):
        PickAndPlace(rotary, margin=0.3)


def test_a_robot_without_a_standard_cycle_needs_its_points(rotary) -> None:
    """No cycle centre: pick and place are required, both, horizontally apart, unscaled."""
    generic = ParallelRobot(rotary.robot)  # the same model, no robot file behind it,
    generic.actuator_motion = rotary.actuator_motion  # with the closed forms (fast reach)
    with pytest.raises(ConfigError, match="give its cycle points pick and place") as err:
        PickAndPlace(generic)
    assert err.value.key == "pick"
    with pytest.raises(ConfigError, match="place is missing"):
        by_name("pick_and_place", generic, pick=(-0.05, 0.0, -0.55))
    with pytest.raises(ConfigError, match="scale"):
        PickAndPlace(generic, pick=(-0.05, 0, -0.55), place=(0.05, 0, -0.5), scale=0.5)
    with pytest.raises(ConfigError, match="horizontally apart"):
        PickAndPlace(generic, pick=(0.0, 0, -0.55), place=(0.0, 0, -0.5))
    pp = PickAndPlace(generic, pick=(-0.05, 0.02, -0.55), place=(0.05, 0.02, -0.50),
                      height=0.01)
    assert np.allclose(pp.corners, [[-0.05, 0.02, -0.55], [-0.05, 0.02, -0.54],
                                    [0.05, 0.02, -0.49], [0.05, 0.02, -0.50]], atol=1e-15)
    assert pp.width == pytest.approx(np.hypot(0.1, 0.05), rel=1e-15)


def test_the_linear_delta_cycle_is_the_same_from_its_file_and_from_the_robot(delta) -> None:
    """The robot and its robot file give the bit-identical cycle (the rod rule for both)."""
    a, b = PickAndPlace(DeltaParameters()), PickAndPlace(delta)
    t = np.linspace(-0.1, 0.6, 301)
    assert a.scale == b.scale and a.min_rod_height == b.min_rod_height
    assert all(np.array_equal(x, y) for x, y in zip(a.sample(t), b.sample(t), strict=True))


def _free_response_error(cs: CoupledSystem, op, res, end: float) -> float:
    """Max |y_nonlinear - y_linear| / max |y_nonlinear - y_op| (platform x, y, z) after ``end``."""
    lm = coupled_linear_model(cs, op=op)
    k0 = int(np.searchsorted(res.t, end - 1e-12))
    basis = manifold_basis(cs, op).transform
    s0 = np.linalg.lstsq(basis, res.x[k0] - op.x, rcond=None)[0]
    rows = [lm.output_index(f"platform_{a}") for a in "xyz"]
    dt = float(res.t[k0 + 1] - res.t[k0])
    step = scipy.linalg.expm(lm.A * dt)
    linear, s = [], s0
    for _ in range(res.t.size - k0):
        linear.append(lm.C[rows] @ s)
        s = step @ s
    simulated = res.y[k0:, :3] - op.pose
    return float(np.max(np.abs(simulated - np.array(linear))) / np.max(np.abs(simulated)))


def _vibration_frequencies(cs: CoupledSystem, op, res, start: float) -> list[tuple[float, float]]:
    """Per platform axis: the linear and the fitted frequency [Hz] of the vibration after ``start``.

    The linear model's response from the simulated state at ``start`` is split into its
    modes; the mode (above 20 Hz) with the largest amplitude on the axis is fitted to the
    simulated motion, ``2 Re(a exp((-sigma + i omega) t))``, with ``a``, ``sigma`` and
    ``omega`` free and the other modes' linear response subtracted.
    """
    lm = coupled_linear_model(cs, op=op)
    k0 = int(np.searchsorted(res.t, start - 1e-12))
    s0 = np.linalg.lstsq(manifold_basis(cs, op).transform, res.x[k0] - op.x, rcond=None)[0]
    lam, vec = np.linalg.eig(lm.A)
    weights = np.linalg.solve(vec, s0)
    t = res.t[k0:] - res.t[k0]
    out = []
    for axis in range(3):
        amplitude = (lm.C[lm.output_index(f"platform_{'xyz'[axis]}")] @ vec) * weights
        j = int(np.argmax(np.where(lam.imag > 2.0 * np.pi * 20.0, np.abs(amplitude), 0.0)))
        pair = [j, int(np.argmin(np.abs(lam - np.conj(lam[j]))))]
        rest = np.real(np.exp(np.outer(t, lam)) @ np.where(np.isin(np.arange(lam.size), pair),
                                                           0.0, amplitude))
        simulated = res.y[k0:, axis] - op.pose[axis] - rest

        def mode(tt, ar, ai, sigma, omega):
            return 2.0 * np.real((ar + 1j * ai) * np.exp((-sigma + 1j * omega) * tt))

        guess = (amplitude[j].real, amplitude[j].imag, -lam[j].real, lam[j].imag)
        fit = scipy.optimize.curve_fit(mode, t, simulated, p0=guess)[0]
        out.append((float(lam[j].imag / (2.0 * np.pi)), float(fit[3] / (2.0 * np.pi))))
    return out


def _cycle(robot, cycle_time: float, scale: float, free: float, **options):
    """Simulate a pick-and-place cycle (RK4) and ``free`` seconds after it."""
    cs = CoupledSystem(robot, "position", baumgarte_rate=500.0)
    traj = PickAndPlace(robot, cycle_time=cycle_time, scale=scale)
    op = cs.operating_point(traj.sample(0.0)[0])
    res = simulate(cs, cycle_time + free, op, reference_function(cs, op, traj), method="rk4",
                   sample_rate_hz=5000.0, **options)
    return cs, traj, op, res


def test_rigid_arms_pick_and_place_compiled(rotary, tmp_path_factory, monkeypatch) -> None:
    """Rigid arms, compiled RK4, the standard 0.5 s cycle.

    The loops stay closed, it moves and settles, the free response after it is the linear
    model's (measured: loops 6.6e-12 m, 5.4e-4), and so are the frequencies of the
    structure's vibration once the servo has settled.
    """
    monkeypatch.setenv("PINFLEX_CACHE", str(tmp_path_factory.mktemp("rk4_cache")))
    cs, traj, op, res = _cycle(rotary, 0.5, 1.0, 0.2, jit=True)  # the standard cycle
    moving = res.t <= traj.duration
    assert np.max(res.loop_residual[moving]) <= LOOPS_M
    reference = traj.sample(res.t)[0]
    assert np.ptp(res.output("platform_x")) > 0.9 * np.ptp(reference[:, 0])  # it did move
    # back at the pick point 30 ms after the cycle: the servo's lag (the 8.7 Hz pair,
    # decaying at 91 1/s) has fallen to a few percent of the move
    assert np.max(np.abs(res.y[-1, :3] - traj.corners[0])) < 0.05 * traj.width
    assert _free_response_error(cs, op, res, traj.duration) <= FREE_RESPONSE_REL
    # 0.1 s after the cycle the servo's creep has gone (e^-9): the vibration left is the
    # structure's (117.5 Hz in x and y, 158.5 Hz in z), at the linear model's frequencies
    for linear_hz, simulated_hz in _vibration_frequencies(cs, op, res, traj.duration + 0.1):
        assert linear_hz > 100.0
        assert abs(simulated_hz / linear_hz - 1.0) <= VIBRATION_REL


def test_flexible_arms_pick_and_place() -> None:
    """Flexible arms: the arms' 3.6 kHz shapes make the step 4x smaller, so a short cycle.

    Not compiled here: the flexible-arm chunk takes ~100 s to compile on a loaded machine;
    the compiled chunk equals the interpreted one to 1e-12 (tests/test_fixed_step.py).
    """
    robot = RotaryDelta(FLEXIBLE)
    cs, traj, op, res = _cycle(robot, 0.04, 0.005, 0.015)
    assert np.max(res.loop_residual) <= LOOPS_M
    arm = np.column_stack([res.output(f"arm_{i}.midspan_{a}") for i in (1, 2, 3) for a in "yz"])
    assert np.max(np.abs(arm)) > 1e-7  # the arms bend with the move
    assert _free_response_error(cs, op, res, traj.duration) <= FREE_RESPONSE_REL


def test_cli_simulates_the_rotary_pick_and_place(tmp_path, capsys) -> None:
    """``pinflex simulate --trajectory pick_and_place`` on the rotary kind starts at the pick."""
    robot = tmp_path / "rotary.toml"
    robot.write_text('[robot]\nkind = "rotary_delta"\n')
    out = tmp_path / "pp.npz"
    status = cli_main.main(["simulate", "--config", str(robot), "--trajectory",
                            "pick_and_place", "--duration", "0.003", "--method", "rk4",
                            "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    summary = json.loads(captured.out)
    assert summary["max_loop_residual_m"] <= LOOPS_M
    start = RotaryDeltaParameters().home_pose - [0.1525, 0.0, 0.0]
    assert np.max(np.abs(np.load(out)["platform"][0] - start)) < 1e-9


def test_a_move_is_refused_at_its_first_unreachable_sample(rotary) -> None:
    """The time named is the first sample past where the closed form stops reaching."""
    from pinflex.motion.trajectories import CHECK_SAMPLES, PointToPoint

    start, target = RotaryDeltaParameters().home_pose, np.array([0.8, 0.0, -0.55])
    free = PointToPoint(start, target, 1.0)  # unchecked
    params = RotaryDeltaParameters()
    lo, hi = 0.0, 1.0
    for _ in range(60):  # where the path leaves the closed form's reach [s]
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _reachable(params, free.sample([mid])[0]) else (lo, mid)
    with pytest.raises(UnreachablePoseError, match=r"PointToPoint leaves the workspace at "
                       r"t = ([0-9.]+) s") as err:
        PointToPoint(start, target, 1.0, params=rotary)
    named = float(str(err.value).split("at t = ")[1].split(" s")[0])
    spacing = 1.0 / (CHECK_SAMPLES - 1)
    assert hi <= named + 1e-6 <= hi + spacing + 1e-6


def test_a_robot_file_of_another_kind_is_checked_through_its_robot() -> None:
    """A rotary robot-file object stands for its robot (built through the kind registry)."""
    from pinflex.motion.trajectories import trajectory_by_name

    move = trajectory_by_name("point_to_point", RotaryDeltaParameters())
    assert np.array_equal(move.sample(0.0)[0], RotaryDeltaParameters().home_pose)
    with pytest.raises(UnreachablePoseError, match="leaves the workspace"):
        trajectory_by_name("point_to_point", RotaryDeltaParameters(), target=(0.8, 0, -0.55))


def test_shape_reads_a_named_trajectory_through_the_same_path() -> None:
    """``pinflex shape --trajectory NAME`` builds its move as ``simulate`` does (it exited 1)."""
    import argparse

    from pinflex.cli.shape import _move

    move = _move(DeltaParameters(), argparse.Namespace(trajectory="point_to_point"))
    assert np.array_equal(move.sample(0.2)[0], [0.02, 0.0, 0.02])
