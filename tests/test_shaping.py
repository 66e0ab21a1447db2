"""Input shaping of moves: excited modes, robust multi-band shapers, the shaped move, checks.

The printer-like Delta (``examples/printer_delta.toml``, velocity loop) is the
robot of the shaping claims: one pinflex shaper cuts the residual vibration of
a standard move (30 mm along x in 0.12 s, S-curve) by >= 10x at every pose of a
5 x 5 x 3 grid on the linear model, and on the nonlinear simulation at the
centre and at an edge pose.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_helpers import PRINTER

from pinflex.coupled.linearization import coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.motion import shaping
from pinflex.motion.shapers import KIND_NAMES, zv
from pinflex.motion.shaping import (
    ExcitedMode,
    ShapedTrajectory,
    command_derivatives,
    design_for_bands,
    excited_modes,
    grid_duration,
    linear_residuals,
    mode_bands,
    shape_move,
    verify_move,
)
from pinflex.motion.trajectories import PointToPoint
from pinflex.params import load_parameters
from pinflex.sweep.workspace_map import make_grid

HALF_MOVE = np.array([0.015, 0.0, 0.0])
"""Half the standard printer move [m]: 30 mm along x, centred on the pose."""

MOVE_TIME_S = 0.12
"""Duration of the standard move [s] (peak acceleration 11.6 m/s^2)."""

GRID_BOUNDS = np.array([[-0.08, 0.08], [-0.08, 0.08], [-0.10, 0.0]])
"""The printer's volume [m]: +-80 mm in x and y, 100 mm down from home."""

REQUIRED_CUT = 10.0
"""The shaping claim: residual vibration unshaped / shaped at every pose."""

LINEAR_VS_NONLINEAR_REL = 0.3
"""Unshaped residual, linear model (linearized at the start) against the nonlinear
simulation [relative]: the 30 mm move changes the Jacobians by ~10 % along it and the
residual is a sum of two modes' amplitudes, so agreement is only to tens of percent."""


def standard_move(centre: np.ndarray, params) -> PointToPoint:
    """The standard printer move centred on ``centre`` [m]."""
    return PointToPoint(centre - HALF_MOVE, centre + HALF_MOVE, MOVE_TIME_S, "scurve",
                        params=params)


@pytest.fixture(scope="module")
def printer():
    """The printer-like Delta and its coupled system (velocity loop)."""
    params = load_parameters(PRINTER)
    return params, CoupledSystem(params, "velocity")


@pytest.fixture(scope="module")
def printer_design(printer):
    """One shaper for the standard move over the printer's volume (3 x 3 x 2 design grid)."""
    params, cs = printer
    coarse = make_grid(params, (3, 3, 2), GRID_BOUNDS).points()[1]
    return shape_move(cs, standard_move(np.zeros(3), params), workspace_poses=coarse)


@pytest.fixture(scope="module")
def reference_cs(reference_params):
    """The reference robot's coupled system (position loop)."""
    return CoupledSystem(reference_params, "position")


# -------------------------------------------------------------- excitation
def test_command_derivatives_are_the_ik_jacobian(reference_cs, delta, printer):
    """Position loop: K0 e = (ds/dp) e (closed-form Jacobian); velocity loop: K1 e = J e / (n l)."""
    pose = np.array([0.03, -0.02, 0.01])
    e = np.array([0.6, 0.0, 0.8])
    k0, k1 = command_derivatives(reference_cs, reference_cs.operating_point(pose), e)
    np.testing.assert_allclose(k0, delta.kinematics.jacobian(pose) @ e, rtol=1e-8, atol=1e-10)
    np.testing.assert_array_equal(k1, 0.0)
    params, cs = printer
    k0, k1 = command_derivatives(cs, cs.operating_point(pose), e)
    drive = params.drive
    from pinflex.delta.kinematics import DeltaKinematics

    expected = DeltaKinematics(params).jacobian(pose) @ e / (drive.gear_ratio * drive.transmission)
    np.testing.assert_allclose(k1, expected, rtol=1e-12)
    np.testing.assert_array_equal(k0, 0.0)


def test_excited_modes_are_the_coupled_modes_and_follow_symmetry(reference_cs):
    """The modes are coupled_modes' and a vertical move at the centre spares the pairs."""
    modes = excited_modes(reference_cs, np.zeros(3), [0.0, 0.0, 1.0])
    ref = coupled_modes(reference_cs, np.zeros(3))
    np.testing.assert_allclose([m.frequency_hz for m in modes], np.sort(ref.frequencies_hz),
                               rtol=1e-9)
    assert max(m.relative for m in modes) == 1.0
    # a vertical move at the centre cannot excite the horizontal pairs: every mode with
    # a share above 1e-6 is a symmetric (non-repeated) one
    freqs = np.array([m.frequency_hz for m in modes])
    for m in modes:
        repeated = np.count_nonzero(np.abs(freqs - m.frequency_hz) < 1e-6 * m.frequency_hz) > 1
        if repeated:
            assert m.relative < 1e-6, m


def test_mode_bands_group_and_keep_the_lowest_damping():
    """Synthetic modes: the gap splits bands, the least damping is kept, the weak dropped."""
    pose = np.zeros(3)
    modes = [ExcitedMode(pose, f, z, p, p / 4.0) for f, z, p in
             [(58.0, 0.03, 4.0), (66.0, 0.02, 3.0), (103.0, 0.01, 1.0), (260.0, 0.01, 0.01)]]
    bands = mode_bands(modes)
    assert [(b.f_min, b.f_max, b.damping_ratio, b.count) for b in bands] == [
        (58.0, 66.0, 0.02, 2), (103.0, 103.0, 0.01, 1)]
    with pytest.raises(ConfigError, match="fraction"):
        mode_bands(modes, fraction=0.0)


def test_best_kind_is_the_shortest_within_tolerance(printer_design):
    """'best' against every kind designed in full (the pruned ones included)."""
    design = printer_design.design
    bands = [b.band for b in design.bands]
    full = {k: design_for_bands(bands, k) for k in KIND_NAMES}
    meeting = {k: d.added_delay for k, d in full.items() if d.worst_case <= 0.05}
    assert meeting, {k: d.worst_case for k, d in full.items()}
    assert design.added_delay == pytest.approx(min(meeting.values()), rel=1e-12)
    assert design.kind == min(meeting, key=meeting.get)
    assert design.worst_case <= 0.05
    with pytest.raises(ConfigError, match="excites no oscillatory mode"):
        design_for_bands([])


# ------------------------------------------------------------ shaped move
def test_shaped_trajectory_is_the_sampled_convolution(printer):
    """The analytic shaped move equals Shaper.apply on the samples (impulses on the grid)."""
    params, _ = printer
    base = standard_move(np.zeros(3), params)
    shaper = zv(50.0)  # impulses at 0 and 10 ms: on the 0.1 ms grid, so apply() is exact
    shaped = ShapedTrajectory(base, shaper)
    t = 1e-4 * np.arange(int(round(base.duration / 1e-4)) + 1)
    pose = base.sample(t)[0]
    expected = shaper.apply(t, pose, extend=True)
    t_out = 1e-4 * np.arange(expected.shape[0])
    np.testing.assert_allclose(shaped.sample(t_out)[0], expected, rtol=0.0, atol=1e-15)
    assert shaped.duration == pytest.approx(base.duration + 0.01, abs=1e-15)
    p_end, v_end, a_end = shaped.sample(shaped.duration + 0.01)
    np.testing.assert_allclose(p_end, HALF_MOVE, atol=1e-15)
    assert not np.any(v_end) and not np.any(a_end)


def test_grid_duration_gives_the_exact_step():
    """Every simulated move is split into steps of exactly 1/rate (one compiled integrator)."""
    for span in (0.1, 0.1337, 0.3213, 1.0):
        d = grid_duration(span, 5000.0)
        n = round(d * 5000.0)
        assert d >= span - 1e-12 and d - span < 0.05
        assert d / n == 1.0 / 5000.0


# ------------------------------------------------------------- the claims
def test_printer_shaper_cuts_residual_10x_on_a_5x5x3_grid(printer, printer_design):
    """Linear model at each of the 75 poses, one shaper for all: >= 10x less residual."""
    params, cs = printer
    shaper = printer_design.design.shaper
    cuts = []
    for pose in make_grid(params, (5, 5, 3), GRID_BOUNDS).points()[1]:
        base = standard_move(pose, params)
        plain, shaped = linear_residuals(cs, [base, ShapedTrajectory(base, shaper)])
        cuts.append(plain / shaped)
    assert min(cuts) >= REQUIRED_CUT, (min(cuts), printer_design.design.added_delay)
    assert 0.0 < printer_design.design.added_delay < 0.05  # a few belt-mode periods


@pytest.mark.parametrize("centre", [(0.0, 0.0, 0.0), (0.08, -0.08, -0.1)],
                         ids=["centre", "edge"])
def test_printer_shaper_cuts_residual_10x_nonlinear(printer, printer_design, centre):
    """The nonlinear simulation at the centre and an edge: >= 10x, physical peaks."""
    params, cs = printer
    base = standard_move(np.array(centre), params)
    plain, _ = verify_move(cs, base)
    shaped, _ = verify_move(cs, ShapedTrajectory(base, printer_design.design.shaper))
    assert plain.residual_vibration / shaped.residual_vibration >= REQUIRED_CUT
    assert shaped.arrival == pytest.approx(base.duration + printer_design.design.added_delay)
    # the measured peaks are physical: under the 24 V supply, the same order for both moves
    assert 0.0 < shaped.peak_voltage < params.drive.supply_voltage
    assert shaped.peak_current == pytest.approx(plain.peak_current, rel=0.3)
    linear = linear_residuals(cs, [base])[0]
    assert linear == pytest.approx(plain.residual_vibration, rel=LINEAR_VS_NONLINEAR_REL)


# -------------------------------------------------------------------- CLI
def test_cli_shape_printer(cli, tmp_path):
    """The command's JSON: impulses, bands, Klipper section, mass study, figure."""
    figure = tmp_path / "shaper.png"
    status, out, err = cli("shape", "--config", PRINTER, "--loop", "velocity", "--move-only",
                           "--no-verify", "--effector-masses", "0.12", "0.24", "--figure", figure,
                           "--json")
    assert status == 0, err
    res = json.loads(out)
    assert math.isclose(sum(res["impulse_amplitudes"]), 1.0, rel_tol=1e-12)
    assert res["added_delay_s"] == pytest.approx(res["impulse_times_s"][-1])
    assert res["bands"][0]["f_min_hz"] > 10.0 and res["bands"][0]["f_max_hz"] < 100.0
    k = res["klipper"]
    assert k["section"].startswith("[input_shaper]\n")
    assert f"shaper_type_x: {k['shaper_type']}" in k["section"]
    # a heavier effector lowers the belt modes; the slider and rod masses in series make
    # the exponent shallower than a lone mass on a spring (-1/2)
    assert k["effector_mass"][1]["freq_x_hz"][1] < k["effector_mass"][0]["freq_x_hz"][0]
    assert -0.5 < k["mass_exponent_x"] < -0.1
    curve = res["sensitivity"][0]
    i0 = int(np.argmin(np.abs(curve["frequency_error"])))
    assert curve["residual"][i0] < 0.05
    assert figure.stat().st_size > 1000


@pytest.mark.parametrize(("args", "message"), [
    (("--target", "0.5", "0", "0"), "leaves the workspace"),
    (("--duration", "0"), "duration"),
    (("--tolerance", "0"), "--tolerance"),
])
def test_cli_shape_bad_input(cli, args, message):
    """An unreachable target, a zero duration or a zero tolerance exits 2 in one sentence."""
    status, _, err = cli("shape", "--move-only", "--no-verify", "--effector-masses", *args)
    assert status == 2
    assert message in err
    assert err.count("\n") == 1


def test_cli_shape_unstable_loop(cli, tmp_path):
    """An unstable closed loop exits 2 naming [control]."""
    robot = tmp_path / "unstable.toml"
    robot.write_text(PRINTER.read_text().replace("kpp = 2000.0", "kpp = 10000.0"))
    status, _, err = cli("shape", "--config", robot, "--move-only", "--no-verify",
                         "--effector-masses")
    assert status == 2
    assert "unstable" in err and "[control]" in err


def test_module_exports():
    """Everything in __all__ exists."""
    assert set(shaping.__all__) <= set(dir(shaping))


def test_cli_flags_a_saturated_move():
    """A simulated move whose voltage reaches the supply is reported saturated."""
    from pinflex.cli.shape import _check_dict
    from pinflex.motion.shaping import MoveCheck

    def check(volts: float) -> MoveCheck:
        return MoveCheck(0.1, 0.02, 1e-6, 0.0, 1.0, volts, 10.0, 1e-6, "rk4")

    assert _check_dict(check(24.0), 24.0)["saturated"]
    assert not _check_dict(check(23.0), 24.0)["saturated"]


def test_move_defaults_start_at_the_robots_home(tmp_path, capsys):
    """`pinflex shape`'s default move runs from the robot's home pose.

    The rotary Delta's home is (0, 0, -L_b), not the origin it cannot reach; the move
    ends 30 mm along x from it.
    """
    from pinflex.cli.main import main as cli

    robot = tmp_path / "rotary.toml"
    robot.write_text('[robot]\nkind = "rotary_delta"\n')
    assert cli(["shape", "--config", str(robot), "--move-only", "--no-verify", "--json"]) == 0
    poses = json.loads(capsys.readouterr().out)["move_poses"]
    assert poses[0] == [0.0, 0.0, -0.55] and poses[-1] == pytest.approx([0.03, 0.0, -0.55])
