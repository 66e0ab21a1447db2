"""Controller blocks: outputs, composition by name, swapping (notch, current loop)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy.polynomial import Polynomial as Poly
from servo_hand import hand_loop

from pinflex.exceptions import ConfigError
from pinflex.linear.model import LinearModel
from pinflex.params import DeltaParameters
from pinflex.servo.control import (
    PI,
    CurrentPI,
    Gain,
    Notch,
    PositionP,
    Series,
    VelocityPI,
    VoltageLimit,
    cascade,
    cascade_from_parameters,
)
from pinflex.servo.loops import lumped_servo_system

HAND_REL = 1e-9
"""Composed model vs hand formula [relative]."""


def _eval(block, z, w):
    f = block.function()
    zdot, y = f(z, w)
    return np.asarray(zdot.full()).ravel(), np.asarray(y.full()).ravel()


def test_position_p_and_velocity_pi_outputs():
    """The P and PI blocks' names, states and outputs equal their hand formulas."""
    p = PositionP(1e4)
    assert p.input_names == ("position_ref", "slider_position")
    assert p.output_names == ("speed_ref",) and p.n_states == 0
    _, y = _eval(p, [], [0.02, 0.015])
    assert y[0] == pytest.approx(1e4 * 0.005, rel=1e-15)
    v = VelocityPI(2.0, 0.02)
    assert v.state_names == ("motor_speed_error_integral",)
    zdot, y = _eval(v, [0.3], [10.0, 4.0])
    assert zdot[0] == 6.0
    assert y[0] == pytest.approx(2.0 * (6.0 + 0.3 / 0.02), rel=1e-15)


def test_cascade_wires_by_name_and_saturates():
    """The cascade wires P into PI by signal name and saturates the voltage."""
    c = cascade(1e4, 2.0, 0.02, voltage_limit=200.0)
    assert c.input_names == ("position_ref", "slider_position", "motor_speed")
    assert c.output_names == ("voltage",)
    assert c.state_names == ("motor_speed_error_integral",)
    zdot, y = _eval(c, [0.001], [0.0101, 0.01, 0.5])
    e = 1e4 * 0.0001 - 0.5
    assert zdot[0] == pytest.approx(e, rel=1e-12)
    assert y[0] == pytest.approx(2.0 * (e + 0.001 / 0.02), rel=1e-12)
    _, y = _eval(c, [0.0], [1.0, 0.0, 0.0])
    assert y[0] == 200.0
    zdot, values = c.signals(ca.SX.sym("z", 1), ca.SX.sym("w", 3))
    assert set(values) == {"position_ref", "slider_position", "motor_speed", "speed_ref",
                           "voltage"}
    p = DeltaParameters()
    unlimited = cascade_from_parameters(p, saturation=None)
    assert [type(b) for b in unlimited.blocks] == [PositionP, VelocityPI]
    assert isinstance(cascade_from_parameters(p, "smooth").blocks[-1], VoltageLimit)


def test_notch_transfer_function():
    """The notch equals its second-order numerator over denominator."""
    n = Notch(230.0, zeta_zero=0.02, zeta_pole=0.4)
    f = n.function()
    z, w = ca.SX.sym("z", 2), ca.SX.sym("w", 1)
    zdot, y = f(z, w)
    model = LinearModel.from_casadi(z, w, zdot, y)
    w0 = 2 * np.pi * 230.0
    num = Poly([w0**2, 2 * 0.02 * w0, 1.0])
    den = Poly([w0**2, 2 * 0.4 * w0, 1.0])
    freqs = np.geomspace(1.0, 1e4, 300)
    s = 2j * np.pi * freqs
    h = model.frequency_response(freqs, "u0", "y0")
    assert np.abs(h / (num(s) / den(s)) - 1.0).max() < HAND_REL
    assert model.dc_gain("u0", "y0") == pytest.approx(1.0, rel=1e-14)
    assert abs(model.frequency_response(230.0, "u0", "y0")[0]) == pytest.approx(0.05, rel=1e-9)


def test_swapping_in_a_notch_changes_only_the_controller():
    """Velocity loop with a notch on the voltage: T = C N G / (1 + C N G), by hand."""
    p = DeltaParameters()
    notch = Notch(200.0, 0.05, 0.5)
    ctrl = Series(VelocityPI(p.control.kpv, p.control.tiv), notch)
    model = lumped_servo_system(p, "velocity", controller=ctrl).linear_model()
    assert "voltage_notch_1_2" in model.state_names
    freqs = np.geomspace(1.0, 1e3, 100)
    s = 2j * np.pi * freqs
    open_hand = hand_loop(p, "open")
    g = open_hand.n_cmd(s) / open_hand.den(s)  # speed / voltage
    c = p.control.kpv * (1 + 1 / (p.control.tiv * s))
    w0 = 2 * np.pi * 200.0
    nn = (s**2 + 2 * 0.05 * w0 * s + w0**2) / (s**2 + 2 * 0.5 * w0 * s + w0**2)
    ref = c * nn * g / (1 + c * nn * g)
    h = model.frequency_response(freqs, "speed_ref_1", "motor_speed_1")
    assert np.abs(h / ref - 1.0).max() < HAND_REL


def test_current_loop_inside_the_cascade():
    """P -> PI (speed, outputs current_ref) -> PI (current): stable, DC gain 1."""
    p = DeltaParameters()
    ctrl = Series(PositionP(1e4), VelocityPI(0.5, 0.01, output="current_ref"),
                  CurrentPI(10.0, 0.005), VoltageLimit(200.0, "smooth"))
    assert ctrl.input_names == ("position_ref", "slider_position", "motor_speed", "current")
    system = lumped_servo_system(p, "position", controller=ctrl)
    assert system.input_names[:2] == ("position_ref_1", "load_torque_1")
    model = system.linear_model()
    assert np.all(model.poles().eigenvalues.real < 0.0)
    assert model.dc_gain("position_ref_1", "slider_1") == pytest.approx(1.0, rel=1e-9)
    assert model.dc_gain("position_ref_1", "motor_current_1") == pytest.approx(0.0, abs=1e-9)


def test_errors_name_the_problem():
    """Empty or mixed series, clashing states and bad gains are refused."""
    with pytest.raises(ConfigError, match="Series needs at least one block"):
        Series()
    with pytest.raises(ConfigError, match="Series takes controller blocks, got int"):
        Series(PositionP(1.0), 3)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="two blocks have states of the same name"):
        Series(VelocityPI(1.0, 0.1), VelocityPI(2.0, 0.1))
    with pytest.raises(ConfigError, match="control.kpp = -1.0: must be a finite number >= 0"):
        PositionP(-1.0)
    with pytest.raises(ConfigError, match="control.tiv = 0.0: must be a finite number > 0"):
        VelocityPI(1.0, 0.0)
    with pytest.raises(ConfigError, match="k = nan"):
        Gain(float("nan"), "a", "b", "c")
    with pytest.raises(ConfigError, match="ti = -1.0"):
        PI(1.0, -1.0, "a", "b", "c")
    with pytest.raises(ConfigError, match="saturation = 'soft': must be one of hard, smooth"):
        VoltageLimit(200.0, "soft")
    with pytest.raises(ConfigError, match="freq_hz = 0.0"):
        Notch(0.0)
    with pytest.raises(ConfigError, match="inputs: expected 2 entries, got 3"):
        PositionP(1.0).output(None, [1.0, 2.0, 3.0])
    assert "PositionP(inputs=('position_ref', 'slider_position')" in repr(PositionP(1.0))
