"""RK4 with ``unresolved="damp"``: modes above the output's Nyquist rate only kept stable."""

import json
import math

import numpy as np
import pytest
from oscillator import rk4_oscillator

from pinflex.cli.main import main
from pinflex.coupled import fixed_step
from pinflex.coupled.free_vibration import free_vibration
from pinflex.coupled.simulate import reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError, SimulationError
from pinflex.motion.trajectories import by_name
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.results import read_simulation
from pinflex.rotary.robot import RotaryDelta

HOME = np.array([0.0, 0.0, -0.55])
"""The flexible-arm rotary Delta's home pose [m]."""

DAMP_VS_KEEP_M = 1e-11
"""Platform position with the unresolved modes damped vs kept, a smooth move at 2 kHz [m]:
the move hardly excites the arms' ~3.6 kHz shapes (4e-13 m seen over the whole 0.3 s move;
either differs from IDAS at rtol 1e-8 by 1e-10 m)."""

RATES_FLEXIBLE_ARMS = (2 * math.pi * 690.4, 2 * math.pi * 2469.9, 2 * math.pi * 3589.5)
"""The flexible-arm rotary Delta at home [1/s]: the fastest mode under a 2 kHz output's
Nyquist rate, under a 5 kHz output's, and the spectral radius (the arms' second shapes)."""


@pytest.fixture(scope="module")
def move():
    """The flexible-arm rotary Delta (position loops) and the start of a point-to-point move."""
    params = RotaryDeltaParameters().with_values(**{"arm.flexible": True})
    cs = CoupledSystem(RotaryDelta(params), "position", baumgarte_rate=500.0)
    op = cs.operating_point(HOME)
    traj = by_name("point_to_point", None, start=tuple(HOME),
                   target=tuple(HOME + [0.05, -0.03, 0.03]), duration=0.3)
    return cs, op, reference_function(cs, op, traj)


def test_damped_amplification_is_what_the_step_does():
    """R(i y) in closed form against RK4 on an oscillator at y = 2.5; |R| <= 1 up to there."""
    omega, steps = 2 * math.pi * 3590.0, 6
    h = fixed_step.MAX_DAMPED_OMEGA_H / omega
    state, phasor = rk4_oscillator(omega, h, steps)
    np.testing.assert_allclose(state, [phasor.real, phasor.imag], rtol=0, atol=1e-14)
    assert abs(phasor) == pytest.approx(0.5082**steps, rel=1e-3)  # half the amplitude a step
    y = np.linspace(1e-3, fixed_step.MAX_DAMPED_OMEGA_H, 2001)
    r = np.abs([fixed_step.rk4_amplification(1j * v) for v in y])
    np.testing.assert_allclose(r**2, 1 - y**6 / 72 + y**8 / 576, rtol=0, atol=1e-13)
    assert np.all(r <= 1.0) and r.min() == pytest.approx(0.5, abs=1e-6)  # at y = sqrt 6
    assert np.max(-np.log(r) / y) == pytest.approx(0.2844, abs=1e-4)  # damping ratio
    assert fixed_step.RK4_STABILITY_LIMIT / fixed_step.MAX_DAMPED_OMEGA_H > 1.13  # the margin


def test_damp_rule_steps():
    """2 kHz output: 5 steps of 100 us instead of 12; 5 kHz: the resolved 2.47 kHz sets 6."""
    at_2k, at_5k, rho = RATES_FLEXIBLE_ARMS
    assert fixed_step.substeps_for(rho, 5e-4, resolved=at_2k, unresolved="damp") == 5
    assert fixed_step.substeps_for(rho, 5e-4, resolved=at_2k) == 12
    assert rho * 1e-4 <= fixed_step.MAX_DAMPED_OMEGA_H < rho * 5e-4 / 4
    assert fixed_step.substeps_for(rho, 2e-4, resolved=at_5k, unresolved="damp") == 6
    # an output that resolves every mode: the same step either way
    assert (fixed_step.substeps_for(rho, 2e-4, unresolved="damp")
            == fixed_step.substeps_for(rho, 2e-4))
    with pytest.raises(ConfigError, match="max_step"):  # a given step beyond stability
        fixed_step.substeps_for(rho, 5e-4, 1.01 * fixed_step.RK4_STABILITY_LIMIT / rho,
                                at_2k, "damp")
    with pytest.raises(ConfigError, match="unresolved"):
        fixed_step.substeps_for(rho, 5e-4, resolved=at_2k, unresolved="drop")


def test_damped_move_matches_the_kept_one(move):
    """The move's start at 2 kHz: damped and kept unresolved modes give the same platform."""
    cs, op, cmd = move
    damp = simulate(cs, 0.03, op, cmd, method="rk4", sample_rate_hz=2000.0, unresolved="damp")
    keep = simulate(cs, 0.03, op, cmd, method="rk4", sample_rate_hz=2000.0)
    assert damp.rk4_step == pytest.approx(1e-4) and keep.rk4_step == pytest.approx(5e-4 / 12)
    assert (damp.rk4_unresolved, keep.rk4_unresolved) == ("damp", "keep")
    assert np.max(np.abs(damp.y[:, :3] - keep.y[:, :3])) < DAMP_VS_KEEP_M
    assert np.ptp(damp.output("platform_x")) > 1e-4  # it moved
    assert np.max(damp.loop_residual) < 1e-9


def test_step_stays_stable_along_the_motion(move):
    """The spectral radius moves with the pose: rho h stays inside the margin over the move."""
    cs, _op, _cmd = move
    poses = HOME + np.linspace(0.0, 1.0, 4)[:, None] * [0.05, -0.03, 0.03]
    worst = fixed_step.check_step_along(cs, poses, 1e-4)
    assert fixed_step.MAX_DAMPED_OMEGA_H * 0.8 < worst < fixed_step.MAX_DAMPED_OMEGA_H
    rho = fixed_step.spectral_radius(cs, cs.operating_point(poses[-1]))
    with pytest.raises(SimulationError, match="unstable at the pose"):
        fixed_step.check_step_along(cs, poses, 1.01 * fixed_step.RK4_STABILITY_LIMIT / rho)


def test_damped_free_vibration_keeps_the_resolved_frequency(move):
    """The platform's free vibration at a 2 kHz output, unresolved modes damped: 0.1 %."""
    cs, op, _cmd = move
    fv = free_vibration(cs, op, duration=0.02, method="rk4", sample_rate_hz=2000.0,
                        unresolved="damp")
    assert fv.result.rk4_step == pytest.approx(1e-4)
    assert abs(fv.simulated_hz / fv.linear_hz - 1.0) <= 1e-3
    assert fv.simulated_decay == pytest.approx(fv.linear_decay, rel=1e-3)


def test_unresolved_refusals_and_cli(move, tmp_path, capsys):
    """A bad ``unresolved``, or one with bdf, is a ConfigError; the CLI flag and its exit 2."""
    cs, op, _cmd = move
    with pytest.raises(ConfigError, match="unresolved"):
        simulate(cs, 0.001, op, method="rk4", unresolved="hide")
    with pytest.raises(ConfigError, match="rk4"):
        simulate(cs, 0.001, op, unresolved="damp")
    traj = tmp_path / "step.toml"
    traj.write_text('name = "step"\nstart = [0.0, 0.0, 0.0]\ntarget = [0.0, 0.0, 1e-6]\n')
    out = tmp_path / "out.npz"
    assert main(["simulate", "--trajectory", str(traj), "--duration", "0.002", "--out",
                 str(out), "--method", "rk4", "--unresolved", "damp", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["unresolved"] == "damp" and summary["method"] == "rk4"
    saved = read_simulation(out)
    assert saved.method == "rk4" and saved.rk4_unresolved == "damp"  # the file says so
    assert main(["simulate", "--trajectory", str(traj), "--out", str(out), "--method", "rk4",
                 "--unresolved", "drop"]) == 2
    assert "--unresolved" in capsys.readouterr().err
