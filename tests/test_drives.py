"""The CasADi servo drive: transfer functions against hand derivations, saturation."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy.polynomial import Polynomial as Poly

from pinflex.exceptions import ConfigError
from pinflex.linear.model import LinearModel
from pinflex.params import DeltaParameters
from pinflex.servo.drives import (
    DRIVE_STATES,
    SMOOTH_SATURATION_KNEE,
    ServoDrive,
    saturate_hard,
    saturate_smooth,
)

HAND_REL = 1e-9
"""Drive transfer functions vs hand derivation [relative] (target 1e-9)."""

FD_REL = 1e-6
"""Central differences (step 1e-6 of the scale) vs CasADi Jacobians [relative]."""


@pytest.fixture
def drive():
    """The reference Delta's servo drive."""
    return ServoDrive.from_parameters(DeltaParameters())


def _clamped_model(drive: ServoDrive) -> LinearModel:
    """The compliant drive with its slider as an input (linear: exact at any point)."""
    x, u, s = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("s")
    return LinearModel.from_casadi(
        x, ca.vertcat(u, s), drive.state_derivative(x, u, s),
        ca.vertcat(x[2], drive.slider_force(x, s), x[0]), state_names=DRIVE_STATES,
        input_names=("voltage", "slider_position"),
        output_names=("rotor_speed", "slider_force", "current"))


def test_names_and_derived_quantities(drive):
    """State names, load inertia, speed-to-slider ratio, voltage limit and function signatures."""
    p = DeltaParameters()
    assert drive.state_names == ("current", "rotor_angle", "rotor_speed")
    assert drive.load_inertia == p.lumped_load_inertia
    assert drive.speed_to_slider == pytest.approx(0.025 * 0.030, rel=1e-15)
    assert drive.voltage_limit == 200.0
    f = drive.function()
    assert f.name_in() == ["x", "voltage", "slider_position"]
    assert f.name_out() == ["xdot", "slider_force"]
    assert drive.function(lumped=True).name_in() == ["x", "voltage", "load_torque"]


def test_compliant_drive_with_clamped_slider_matches_hand_transfer_function(drive):
    # slider held at s = 0: (Ls+R) I = U - K W, J_m s W = K I - b W - n^2 k_g W / s
    """With the slider clamped the compliant drive equals the hand transfer function (HAND_REL)."""
    d = drive.drive
    model = _clamped_model(drive)
    elec = Poly([d.winding_resistance, d.winding_inductance])
    mech = Poly([d.gear_ratio**2 * d.gear_stiffness, d.friction, d.rotor_inertia])  # times 1/s
    char = elec * mech + Poly([0.0, d.torque_constant**2])
    num_speed = Poly([0.0, d.torque_constant])
    f = np.geomspace(0.1, 1e4, 200)
    s = 2j * np.pi * f
    h = model.frequency_response(f, "voltage", "rotor_speed")
    assert np.abs(h / (num_speed(s) / char(s)) - 1.0).max() < HAND_REL
    poles = model.poles().eigenvalues
    for lam in char.roots():
        assert np.abs(poles - lam).min() < HAND_REL * abs(lam)
    # DC: the rotor stalls against the spring; i = u/R, F = K_t u / (R n l)
    assert model.dc_gain("voltage", "rotor_speed") == pytest.approx(0.0, abs=1e-12)
    assert model.dc_gain("voltage", "current") == pytest.approx(1.0 / d.winding_resistance,
                                                                 rel=HAND_REL)
    assert model.dc_gain("voltage", "slider_force") == pytest.approx(
        d.torque_constant / (d.winding_resistance * d.gear_ratio * d.transmission), rel=HAND_REL)
    # the slider sees the gearbox spring k_g / l^2
    assert model.D[1, 1] == pytest.approx(-DeltaParameters().slider_gear_stiffness, rel=1e-14)


def test_lumped_plant_matches_hand_transfer_functions(drive):
    """The lumped plant's DC gains and responses equal the hand transfer functions."""
    d = drive.drive
    x, u, t = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("t")
    model = LinearModel.from_casadi(
        x, ca.vertcat(u, t), drive.lumped_state_derivative(x, u, t),
        ca.vertcat(x[2], drive.lumped_slider_position(x)),
        input_names=("voltage", "load_torque"), output_names=("speed", "slider"))
    j = d.rotor_inertia + DeltaParameters().lumped_load_inertia
    elec = Poly([d.winding_resistance, d.winding_inductance])
    delta = elec * Poly([d.friction, j]) + d.torque_constant**2
    denom = d.winding_resistance * d.friction + d.torque_constant**2
    assert model.dc_gain("voltage", "speed") == pytest.approx(d.torque_constant / denom,
                                                              rel=HAND_REL)
    assert model.dc_gain("load_torque", "speed") == pytest.approx(d.winding_resistance / denom,
                                                                  rel=HAND_REL)
    eig = model.poles().eigenvalues
    for lam in [*delta.roots(), 0.0]:
        assert np.abs(eig - lam).min() <= HAND_REL * max(abs(lam), 1.0)
    f = np.geomspace(1.0, 1e3, 50)
    s = 2j * np.pi * f
    h = model.frequency_response(f, "voltage", "slider")
    ref = drive.speed_to_slider * d.torque_constant / (s * delta(s))
    assert np.abs(h / ref - 1.0).max() < HAND_REL


def test_jacobians_match_central_differences(drive):
    """The drive's CasADi Jacobian equals central differences at random states."""
    rng = np.random.default_rng(1)
    x, u, s = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("s")
    z = ca.vertcat(x, u, s)
    expr = drive.state_derivative(x, u, s)
    f = ca.Function("f", [z], [expr])
    jac = ca.Function("j", [z], [ca.jacobian(expr, z)])
    z0 = rng.normal(size=5) * np.array([5.0, 2.0, 50.0, 100.0, 0.01])
    j_exact = jac(z0).full()
    scale = np.array([5.0, 2.0, 50.0, 100.0, 0.01])
    for k in range(5):
        h = 1e-6 * scale[k]
        e = np.zeros(5)
        e[k] = h
        fd = (f(z0 + e).full() - f(z0 - e).full()).ravel() / (2 * h)
        assert np.allclose(fd, j_exact[:, k], rtol=FD_REL, atol=FD_REL * np.abs(j_exact).max())


def test_hard_saturation():
    """Hard saturation clips at the limit, numerically and symbolically."""
    assert saturate_hard(250.0, 200.0) == 200.0
    assert saturate_hard(-250.0, 200.0) == -200.0
    assert saturate_hard(12.5, 200.0) == 12.5
    u = ca.SX.sym("u")
    f = ca.Function("f", [u], [saturate_hard(u, 200.0)])
    assert float(f(-1e4)) == -200.0 and float(f(3.0)) == 3.0


def test_smooth_saturation_is_exactly_identity_below_the_knee_and_c1_up_to_the_limit():
    """Smooth saturation is the identity below the knee and C1 up to the limit."""
    limit = 200.0
    knee = SMOOTH_SATURATION_KNEE * limit
    inside = np.linspace(-knee, knee, 1001)
    assert np.array_equal(saturate_smooth(inside, limit), inside)
    u = ca.SX.sym("u")
    expr = saturate_smooth(u, limit)
    f = ca.Function("f", [u], [expr])
    df = ca.Function("df", [u], [ca.jacobian(expr, u)])
    assert float(df(0.0)) == 1.0
    # continuity of value and slope at the knee, from both sides
    for sgn in (1.0, -1.0):
        a = sgn * knee
        assert float(f(a + sgn * 1e-9)) == pytest.approx(a, abs=1e-8)
        assert float(df(a + sgn * 1e-9)) == pytest.approx(1.0, abs=1e-9)
    # monotone, bounded, odd, symbolic == numeric
    grid = np.linspace(-5 * limit, 5 * limit, 4001)
    y = saturate_smooth(grid, limit)
    assert np.all(np.diff(y) >= 0.0) and np.all(np.abs(y) <= limit)
    shoulder = np.linspace(knee, limit, 1001)
    ys = saturate_smooth(shoulder, limit)
    assert np.all(np.diff(ys) > 0.0) and np.all(ys < limit)  # strictly inside up to U_max
    assert np.array_equal(y, -saturate_smooth(-grid, limit))
    assert np.allclose(np.array([float(f(v)) for v in grid[::97]]), y[::97], rtol=1e-15)
    assert saturate_smooth(1e6, limit) == pytest.approx(limit, rel=1e-12)
    assert isinstance(saturate_smooth(10.0, limit), float)


def test_errors_name_the_problem():
    """Bad drive parameters and saturation limits are refused with their messages."""
    with pytest.raises(ConfigError, match="ServoDrive needs a pinflex.params.Drive, got dict"):
        ServoDrive({})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="load_inertia = -1.0: must be a finite number >= 0"):
        ServoDrive(DeltaParameters().drive, -1.0)
    with pytest.raises(ConfigError, match="saturation limit = 0.0: must be a positive"):
        saturate_hard(1.0, 0.0)
    with pytest.raises(ConfigError, match="saturation limit = inf"):
        saturate_smooth(1.0, float("inf"))
    with pytest.raises(ConfigError, match="knee = 1.0: must lie in"):
        saturate_smooth(1.0, 10.0, knee=1.0)
