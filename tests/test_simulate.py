"""Nonlinear simulation: step vs linear model, rest under gravity, power balance, file format."""

import casadi as ca
import numpy as np
import pytest

from pinflex.cli.main import main
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.simulate import FORMAT, ForcePulse, reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.delta.robot import Delta
from pinflex.linear.analysis import step_response
from pinflex.motion.trajectories import trajectory_by_name
from pinflex.params import DeltaParameters

STEP_REL = 0.01
"""Nonlinear vs linear response to a 1 um step, relative to its peak (the 1 % target);
observed 5e-6: the quadratic terms are (1e-6 m / 0.2 m) smaller."""

DRIFT_M = 1e-9
"""Loop drift and platform drift at rest over 1 s [m] (the target)."""

POWER_REL = 1e-6
"""Energy balance relative to the energy put in (the target); IDAS at rtol 1e-10 gives ~1e-9."""


@pytest.fixture(scope="module")
def position():
    """The reference Delta's position-loop coupled system."""
    return CoupledSystem(Delta(), "position")


def test_small_step_matches_linear_model(position):
    """A 1 um step response equals the linear model's step response to STEP_REL."""
    cs = position
    op = cs.operating_point(np.zeros(3))
    lm = coupled_linear_model(cs, op=op)
    stepped = op.u[:3] + 1e-6
    res = simulate(cs, 0.01, op, lambda t: (stepped, np.zeros(3)), sample_rate_hz=5000)
    for out in ("platform_z", "slider_1", "motor_speed_2"):
        lin = sum(step_response(lm, res.t, f"position_ref_{i}", out, 1e-6) for i in (1, 2, 3))
        nonlin = res.output(out) - res.output(out)[0]
        assert np.max(np.abs(nonlin - lin)) <= STEP_REL * np.max(np.abs(lin)), out


def test_rest_under_gravity_stays_at_rest(position):
    """At rest under gravity the robot drifts less than DRIFT_M in one second."""
    res = simulate(position, 1.0, sample_rate_hz=200)
    assert np.max(np.abs(res.y[:, :3] - res.y[0, :3])) < DRIFT_M
    assert np.max(res.loop_residual) < DRIFT_M


def test_power_balance_open_loop_without_damping():
    """Undamped open loop: energy in equals stored energy gained plus losses, to POWER_REL."""
    params = DeltaParameters().with_values(**{"rod.damping_ratio": 0.0})
    cs = CoupledSystem(Delta(params), "open")
    op = cs.operating_point(np.zeros(3))
    p = params.drive
    dae = cs.dae_dict
    x = dae["x"]
    u = ca.vertcat(dae["p"])
    cur = x[cs.idx_current.tolist()]
    speed = x[cs.idx_rotor_speed.tolist()]
    volts = u[:3]
    e = ca.SX.sym("e", 2)
    ode = ca.vertcat(dae["ode"], ca.dot(volts, cur),
                     p.winding_resistance * ca.dot(cur, cur) + p.friction * ca.dot(speed, speed))
    integ = ca.integrator("balance", "idas",
                          {"x": ca.vertcat(x, e), "z": dae["z"], "p": dae["p"], "ode": ode,
                           "alg": dae["alg"]}, 0.0, 0.003,
                          {"abstol": 1e-12, "reltol": 1e-9, "suppress_algebraic": True,
                           "max_num_steps": 100000})
    uin = op.u.copy()
    uin[:3] += np.array([20.0, -10.0, 5.0])  # voltage steps [V]
    xdd, lam = cs.accelerations(op.x, uin)
    res = integ(x0=np.concatenate([op.x, [0.0, 0.0]]), z0=np.concatenate([xdd, lam]), p=uin)
    xf = np.array(res["xf"]).ravel()
    stored = [np.sum([float(v) for v in cs.energy(s)]) for s in (op.x, xf[:-2])]
    e_in, e_loss = xf[-2:]
    assert abs(e_in - (stored[1] - stored[0]) - e_loss) <= POWER_REL * abs(e_in)


def test_pick_and_place_keeps_loops_closed(position):
    """A pick-and-place simulation keeps the loop closures within DRIFT_M while lifting."""
    cs = position
    traj = trajectory_by_name("pick_and_place", cs.params)
    op = cs.operating_point(traj.sample(0.0)[0])
    res = simulate(cs, 0.02, op, reference_function(cs, op, traj), rtol=1e-6, atol=1e-10)
    assert np.max(res.loop_residual) < DRIFT_M
    assert res.output("platform_z")[-1] > res.output("platform_z")[0]  # lifting


@pytest.mark.parametrize("loop", ["position", "velocity"])
def test_references_follow_inverse_kinematics(position, loop):
    """Loop references follow the trajectory's IK (positions plus gravity sag, or speeds)."""
    cs = position if loop == "position" else CoupledSystem(position.delta, loop)
    traj = trajectory_by_name("pick_and_place", cs.params)
    op = cs.operating_point(traj.sample(0.0)[0])
    times = np.linspace(0.0, traj.duration, 7)
    values, rates = reference_function(cs, op, traj)(times)
    kin, d = cs.delta.kinematics, cs.params.drive
    for t, val, rate in zip(times, values, rates, strict=True):
        s, sd, sdd = kin.inverse_rates(*traj.sample(t))
        if loop == "position":
            sag = op.u[:3] - kin.inverse(traj.sample(0.0)[0])
            assert np.allclose(val, s + sag, rtol=0, atol=1e-12)
            assert np.allclose(rate, sd, rtol=1e-10, atol=1e-12)
        else:
            assert np.allclose(val * d.gear_ratio * d.transmission, sd, rtol=1e-10, atol=1e-12)
            assert np.allclose(rate * d.gear_ratio * d.transmission, sdd, rtol=1e-10, atol=1e-9)


def test_baumgarte_only_acts_on_the_closures(position):
    """The stabilisation terms vanish on the manifold: same motion, smaller drift."""
    cs = position
    stab = CoupledSystem(cs.delta, "position", baumgarte_rate=500.0)
    traj = trajectory_by_name("pick_and_place", cs.params)
    runs = []
    for system in (cs, stab):
        op = system.operating_point(traj.sample(0.0)[0])
        runs.append(simulate(system, 0.01, op, reference_function(system, op, traj),
                             rtol=1e-7, atol=1e-11))
    assert np.max(np.abs(runs[0].y[:, :3] - runs[1].y[:, :3])) < DRIFT_M
    assert np.max(runs[1].loop_residual) < DRIFT_M


def test_force_pulse_and_file(position, tmp_path):
    """A force pulse pushes the platform down; the saved file has the format and shapes."""
    pulse = ForcePulse(0.001, 0.001, (0.0, 0.0, -5.0))
    res = simulate(position, 0.004, pulses=[pulse], sample_rate_hz=5000)
    z = res.output("platform_z")
    assert z.min() < z[0] - 1e-9  # pushed down
    path = tmp_path / "sim.npz"
    res.save(str(path), "")
    data = np.load(path)
    assert str(data["format"]) == FORMAT
    n = res.t.size
    assert data["q"].shape == (n, 21) and data["eta"].shape == (n, 24)
    for key in ("platform", "sliders", "motor_speed", "motor_current", "voltage", "gear_torque"):
        assert data[key].shape == (n, 3), key
    assert data["rod_midspan_deflection"].shape == (n, 6, 2)
    assert data["loop_residual"].shape == (n,)


def test_cli_simulate(tmp_path, capsys):
    """`pinflex simulate` runs a step file and writes the result file."""
    traj = tmp_path / "step.toml"
    traj.write_text('name = "step"\nstart = [0.0, 0.0, 0.0]\ntarget = [0.0, 0.0, 1e-6]\n')
    out = tmp_path / "out.npz"
    code = main(["simulate", "--trajectory", str(traj), "--duration", "0.002", "--out",
                 str(out), "--json"])
    assert code == 0
    import json

    summary = json.loads(capsys.readouterr().out)
    assert summary["real_time_factor"] > 0
    assert np.load(out)["t"][-1] == pytest.approx(0.002)
