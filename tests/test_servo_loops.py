"""The lumped no-mechanics servo loops against the hand derivation, bandwidths, saturation."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest
from servo_hand import (
    PAPER_KPP_SET,
    PAPER_VELOCITY_SETS,
    hand_loop,
    paper_parameters,
    strip_s,
)

from pinflex.exceptions import ConfigError
from pinflex.linear.analysis import bandwidth_hz
from pinflex.params import DeltaParameters
from pinflex.servo.control import Series, VelocityPI
from pinflex.servo.loops import (
    LOOPS,
    REFERENCE_OF_LOOP,
    check_signals,
    lumped_frequency_response,
    lumped_linear_model,
    lumped_servo_system,
)

HAND_REL = 1e-9
"""Model vs hand derivation [relative]: both exact, double precision (target: 1e-9)."""

FREQS = np.geomspace(1.0, 1000.0, 61)
GAIN_SETS = [(kpv, tiv, kpp) for (kpv, tiv), kpp in itertools.product(PAPER_VELOCITY_SETS,
                                                                       PAPER_KPP_SET)]


@pytest.mark.parametrize("kpv,tiv,kpp", GAIN_SETS)
@pytest.mark.parametrize("loop", LOOPS)
def test_frequency_response_matches_hand_derivation(loop, kpv, tiv, kpp):
    """Each loop's frequency responses equal the hand-derived transfer functions to HAND_REL."""
    p = paper_parameters(kpv, tiv, kpp)
    model = lumped_linear_model(p, loop)
    hand = hand_loop(p, loop)
    for chain, (source, out) in itertools.product((1, 3), itertools.product(
            ("command", "load_torque"),
            ("motor_speed", "slider", "motor_current", "armature_voltage"))):
        inp = (f"{REFERENCE_OF_LOOP[loop]}_{chain}" if source == "command"
               else f"load_torque_{chain}")
        h = model.frequency_response(FREQS, inp, f"{out}_{chain}")
        ref = hand.response(FREQS, source, out)
        if not np.any(ref):  # open loop: the load torque does not reach the voltage
            assert np.abs(h).max() == 0.0
            continue
        err = np.abs(h - ref) / np.abs(ref)
        assert err.max() < HAND_REL, (inp, out, err.max())


def test_chains_are_decoupled_without_mechanics():
    """Without the mechanism, chain 1's reference does not reach chain 2's slider."""
    model = lumped_linear_model(DeltaParameters(), "position")
    h = model.frequency_response(FREQS, "position_ref_1", "slider_2")
    assert np.abs(h).max() == 0.0


@pytest.mark.parametrize("kpv,tiv,kpp", GAIN_SETS)
def test_closed_loop_dc_gains_are_one(kpv, tiv, kpp):
    """Closed loops track with DC gain 1 and reject a constant load torque (integral action)."""
    p = paper_parameters(kpv, tiv, kpp)
    vel = lumped_linear_model(p, "velocity")
    pos = lumped_linear_model(p, "position")
    assert vel.dc_gain("speed_ref_2", "motor_speed_2") == pytest.approx(1.0, rel=HAND_REL)
    assert pos.dc_gain("position_ref_2", "slider_2") == pytest.approx(1.0, rel=HAND_REL)
    # integral action: a constant load torque leaves no steady speed or position error
    assert abs(vel.dc_gain("load_torque_1", "motor_speed_1")) < 1e-9
    assert abs(pos.dc_gain("load_torque_1", "slider_1")) < 1e-12
    # hand DC gains, s factors cancelled
    hand = hand_loop(p, "position")
    num, den = strip_s(hand.n_cmd * hand.nl, hand.den * np.polynomial.Polynomial([0.0, 1.0]))
    assert num(0.0) / den(0.0) == pytest.approx(1.0, rel=HAND_REL)


def test_open_loop_dc_gains_match_hand():
    """Open-loop DC gains from voltage and load torque equal the hand formulas to HAND_REL."""
    p = DeltaParameters()
    d = p.drive
    model = lumped_linear_model(p, "open")
    denom = d.winding_resistance * d.friction + d.torque_constant**2
    assert model.dc_gain("motor_voltage_1", "motor_speed_1") == pytest.approx(
        d.torque_constant / denom, rel=HAND_REL)
    assert model.dc_gain("motor_voltage_1", "motor_current_1") == pytest.approx(
        d.friction / denom, rel=HAND_REL)
    assert model.dc_gain("load_torque_1", "motor_speed_1") == pytest.approx(
        d.winding_resistance / denom, rel=HAND_REL)


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("kpv,tiv,kpp", GAIN_SETS[::4])
def test_poles_match_hand_characteristic_polynomial(loop, kpv, tiv, kpp):
    """The poles equal the roots of the hand characteristic polynomial, three per chain."""
    p = paper_parameters(kpv, tiv, kpp)
    eig = lumped_linear_model(p, loop).poles().eigenvalues
    hand = list(hand_loop(p, loop).poles())
    if loop != "position":
        hand.append(0.0)  # the rotor angle, seen by no loop but the position loop
    hand = np.repeat(np.array(hand, complex), 3)
    assert eig.size == hand.size
    for lam in hand:
        k = np.argmin(np.abs(eig - lam))
        assert abs(eig[k] - lam) <= HAND_REL * max(abs(lam), 1.0)
    # stable apart from the rotor-angle integrators (zero where no position loop acts)
    n_zero = 0 if loop == "position" else 3
    assert np.count_nonzero(np.abs(eig) < 1e-9) == n_zero
    assert np.all(eig[np.abs(eig) >= 1e-9].real < 0.0)


def test_bandwidth_grows_with_gains_over_the_paper_sets():
    """Velocity- and position-loop bandwidths grow with the paper's gain sets."""
    vel = [bandwidth_hz(lumped_linear_model(paper_parameters(kpv, tiv, 1e4), "velocity"),
                        "speed_ref_1", "motor_speed_1") for kpv, tiv in PAPER_VELOCITY_SETS]
    assert vel[0] < vel[1] < vel[2]
    for kpv, tiv in PAPER_VELOCITY_SETS:
        pos = [bandwidth_hz(lumped_linear_model(paper_parameters(kpv, tiv, kpp), "position"),
                            "position_ref_1", "slider_1") for kpp in PAPER_KPP_SET]
        assert pos[0] < pos[1] < pos[2]


def test_bandwidth_is_the_minus_3db_point_of_the_hand_response():
    """The bandwidth is where the hand response falls to 1 / sqrt(2), to 1e-10."""
    p = DeltaParameters()
    hand = hand_loop(p, "position")
    bw = bandwidth_hz(lumped_linear_model(p, "position"), "position_ref_1", "slider_1")
    mag = abs(hand.response(np.array([bw]), "command", "slider")[0])
    assert mag == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-10)
    dense = np.geomspace(0.01, bw, 20001)
    assert np.all(np.abs(hand.response(dense[:-1], "command", "slider")) > 1.0 / np.sqrt(2.0))


def _simulate(p, saturation, step_m, duration_s=1.0):
    system = lumped_servo_system(p, "position", saturation=saturation)
    f = system.function
    x, u = ca.SX.sym("x", f.numel_in(0)), ca.SX.sym("u", f.numel_in(1))
    xdot, y = f(x, u)
    grid = np.linspace(0.0, duration_s, 4001)
    integ = ca.integrator("step", "cvodes", {"x": x, "p": u, "ode": xdot}, 0.0, grid,
                          {"abstol": 1e-10, "reltol": 1e-9})
    ref = np.zeros(f.numel_in(1))
    ref[system.input_names.index("position_ref_1")] = step_m
    xs = integ(x0=np.zeros(f.numel_in(0)), p=ref)["xf"].full()
    ys = ca.Function("out", [x, u], [y]).map(grid.size)(xs, np.tile(ref[:, None], grid.size))
    ys = ys.full()
    return grid, {name: ys[k] for k, name in enumerate(system.output_names)}


@pytest.mark.parametrize("saturation", ["hard", "smooth"])
def test_large_step_saturates_the_voltage_and_recovers(saturation):
    """A 0.05 m step holds the voltage at the supply limit, then settles on the reference."""
    p = DeltaParameters()
    limit = p.drive.supply_voltage
    t, y = _simulate(p, saturation, step_m=0.05)
    u = y["armature_voltage_1"]
    # the unlimited controller would ask k_pv k_pp 0.05 = 1000 V at t = 0+
    assert np.abs(u).max() <= limit * (1.0 + 1e-12)
    assert np.abs(u).max() >= (limit if saturation == "hard" else 0.999 * limit)
    if saturation == "hard":
        assert np.count_nonzero(u == limit) > 10  # held at the limit for a while
    late = t > 0.5
    assert np.abs(u[late]).max() < 0.9 * limit  # back in the linear range
    assert abs(y["slider_1"][-1] - 0.05) < 1e-4  # settled on the reference
    assert np.abs(np.diff(y["slider_1"][t > 0.8])).max() < 1e-6
    # a small step stays linear and follows the linear model
    t, small = _simulate(p, saturation, step_m=1e-5, duration_s=0.2)
    assert np.abs(small["armature_voltage_1"]).max() < 0.9 * limit


def test_custom_controller_is_used():
    """A custom velocity PI gives the same response as the equal gains in the file, to 1e-12."""
    p = DeltaParameters()
    ctrl = Series(VelocityPI(4.0, 0.04))
    a = lumped_linear_model(p.with_values(**{"control.kpv": 4.0, "control.tiv": 0.04}),
                            "velocity")
    b = lumped_servo_system(p, "velocity", controller=ctrl).linear_model()
    assert np.allclose(a.frequency_response(FREQS, "speed_ref_1", "motor_speed_1"),
                       b.frequency_response(FREQS, "speed_ref_1", "motor_speed_1"),
                       rtol=1e-12, atol=0.0)


def test_errors_name_the_problem():
    """Bad loops, mechanism-only signals and unknown signals are refused with their messages."""
    p = DeltaParameters()
    with pytest.raises(ConfigError, match="loop = 'closed': must be one of open, velocity"):
        lumped_linear_model(p, "closed")
    with pytest.raises(ConfigError, match="input 'platform_force_z' needs the mechanism"):
        lumped_frequency_response(p, "position", "platform_force_z", "slider_1", FREQS)
    with pytest.raises(ConfigError, match="output 'platform_x' needs the mechanism"):
        lumped_frequency_response(p, "position", "position_ref_1", "platform_x", FREQS)
    model = lumped_linear_model(p, "position")
    with pytest.raises(ConfigError, match="unknown input 'speed_ref_1' for loop 'position'; "
                                          "the inputs are position_ref_1"):
        check_signals(model, "speed_ref_1", "slider_1", "position")
    with pytest.raises(ConfigError, match="has no controller"):
        lumped_servo_system(p, "open", controller=VelocityPI(1.0, 0.1))
    with pytest.raises(ConfigError, match="must output 'voltage' first"):
        lumped_servo_system(p, "velocity", controller=VelocityPI(1.0, 0.1, output="current_ref"))
