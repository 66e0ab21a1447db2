"""The coupled system: equilibrium, linearization on the manifold, modes and FRF."""

import casadi as ca
import numpy as np
import pytest
import scipy.signal
from linearization_checks import manifold_difference_error

from pinflex.coupled.linearization import (
    coupled_linear_model,
    coupled_modes,
    frf_linear_model,
    manifold_basis,
)
from pinflex.coupled.system import CoupledSystem
from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters
from pinflex.servo.control import cascade

POSE = np.array([0.02, -0.03, -0.05])
"""An off-centre pose (no symmetry helps)."""

AD_REL = 1e-10
"""Fast (matrix) linearization vs AD Jacobian of the nonlinear ODE: two exact paths (~5e-14)."""

FD_REL = 1e-6
"""Central differences (step 1e-7) of the nonlinear ODE: 8e-9 observed (truncation, ~h^2)."""


@pytest.fixture(scope="module", params=["open", "velocity", "position"])
def system(request, delta):
    """The reference Delta's coupled system for each loop."""
    return CoupledSystem(delta, request.param)


def _ad_jacobians(cs, op):
    x = ca.MX.sym("x", cs.n_states)
    u = ca.MX.sym("u", cs.n_inputs)
    xdot, y = cs.rhs(x, u)
    f = ca.Function("j", [x, u], [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                                  ca.jacobian(y, x), ca.jacobian(y, u)])
    return [np.array(m) for m in f(op.x, op.u)]


def test_operating_point_is_at_rest(system):
    """At the operating point the state derivative vanishes to 1e-8 and the pose is held."""
    op = system.operating_point(POSE)
    xdot = system.state_derivative(op.x, op.u)
    # rotor accelerations: a 1e-13 N m torque residual over J_m = 3e-4 kg m^2
    assert np.max(np.abs(xdot)) < 1e-8
    y = np.array(system.outputs(op.x, op.u)).ravel()
    assert np.allclose(y[:3], POSE, atol=1e-12)


def test_linearization_is_exact_jacobian_on_manifold(system):
    """The linear model equals CasADi's exact Jacobians on the manifold basis to AD_REL."""
    op = system.operating_point(POSE)
    lm = coupled_linear_model(system, op=op)
    tr = manifold_basis(system, op).transform
    a, b, c, d = _ad_jacobians(system, op)
    assert np.max(np.abs(a @ tr - tr @ lm.A)) <= AD_REL * np.max(np.abs(lm.A))
    assert np.max(np.abs(b - tr @ lm.B)) <= AD_REL * np.max(np.abs(lm.B))
    assert np.max(np.abs(c @ tr - lm.C)) <= AD_REL * np.max(np.abs(lm.C))
    assert np.max(np.abs(d - lm.D)) <= AD_REL * max(np.max(np.abs(lm.D)), 1.0)


def test_linearization_matches_central_differences(delta):
    """The linear model's A equals central differences along the manifold directions."""
    cs = CoupledSystem(delta, "position")
    op = cs.operating_point(POSE)
    # along unit manifold directions: m, rad, A, V s (h = 1e-7, truncation ~h^2: 8e-9)
    assert manifold_difference_error(cs, op) <= FD_REL


def test_open_loop_has_three_free_rotor_modes(delta):
    """The open loop has three zero eigenvalues (free rotors) and no unstable one."""
    lm = coupled_linear_model(CoupledSystem(delta, "open"), POSE)
    lam = np.linalg.eigvals(lm.A)
    assert np.count_nonzero(np.abs(lam) < 1e-3) == 3
    assert np.all(lam.real < 1e-9)


def test_modes_tend_to_mechanical_as_gains_and_coupling_vanish():
    """kpp, kpv -> 0 and K_t -> 0: the servo no longer acts; the mechanical modes remain."""
    params = DeltaParameters().with_values(**{"drive.torque_constant": 1e-9})
    d = Delta(params)
    mech = d.modes(np.zeros(3)).frequencies_hz
    for eps, tol in ((1e-3, 1e-2), (1e-7, 1e-4)):
        cs = CoupledSystem(d, "position", cascade(eps, eps, 0.02))
        res = coupled_modes(cs, np.zeros(3))
        f = res.frequencies_hz[res.frequencies_hz > 1.0][: mech.size]
        # |lambda| of the lightly damped (zeta = 0.005) modes: omega_n up to O(zeta^2)
        assert np.max(np.abs(f - mech) / mech) < tol


def test_modes_tend_to_open_loop_as_gains_vanish(delta):
    """kpp, kpv -> 0 with the electrics on: the coupled modes become the open-loop ones."""
    open_loop = coupled_modes(CoupledSystem(delta, "open"), np.zeros(3)).frequencies_hz
    res = coupled_modes(CoupledSystem(delta, "position", cascade(1e-7, 1e-7, 0.02)), np.zeros(3))
    assert res.frequencies_hz.size == open_loop.size
    assert np.max(np.abs(res.frequencies_hz - open_loop) / open_loop) < 1e-6


def test_open_loop_frf_peaks_at_mechanical_frequencies(delta):
    """The open-loop platform_z FRF peaks at the mechanical z mode to 1e-3."""
    lm = frf_linear_model(delta.params, np.zeros(3), "open")
    mech = delta.modes(np.zeros(3))
    f = np.geomspace(100.0, 3000.0, 6000)  # 5.7e-4 relative spacing
    mag = np.abs(lm.frequency_response(f, "platform_force_z", "platform_z"))
    peaks = scipy.signal.find_peaks(mag)[0]
    assert peaks.size >= 1
    coarse = f[peaks[np.argmax(mag[peaks])]]
    fine = np.linspace(0.999 * coarse, 1.001 * coarse, 401)
    main = fine[np.argmax(np.abs(lm.frequency_response(fine, "platform_force_z", "platform_z")))]
    z_mode = mech.frequencies_hz[np.argmax(np.abs(mech.shapes[2]))]
    assert main == pytest.approx(z_mode, rel=1e-3)
    for fp in f[peaks]:
        assert np.min(np.abs(mech.frequencies_hz - fp) / fp) < 5e-3  # within the grid and zeta


@pytest.mark.parametrize("loop, inputs", [
    ("open", ["motor_voltage_1", "motor_voltage_2", "motor_voltage_3"]),
    ("velocity", ["speed_ref_1", "speed_ref_2", "speed_ref_3"]),
    ("position", ["position_ref_1", "position_ref_2", "position_ref_3"]),
])
def test_contract_signals_present(delta, loop, inputs):
    """Every contract input and output signal exists, with a finite response."""
    lm = coupled_linear_model(CoupledSystem(delta, loop), np.zeros(3))
    for name in inputs + ["platform_force_x", "platform_force_y", "platform_force_z"]:
        assert name in lm.input_names
    for name in ["platform_x", "platform_y", "platform_z"] + [
        f"{s}_{i}" for s in ("motor_speed", "slider") for i in (1, 2, 3)
    ]:
        assert name in lm.output_names
    h = lm.frequency_response([10.0, 300.0])
    assert np.all(np.isfinite(h))


def test_rod_deflection_errors(delta):
    """Unknown rods, points off the rod and unknown loops are refused."""
    cs = CoupledSystem(delta, "open")
    with pytest.raises(ConfigError, match="unknown flexible link 'rod_9z'"):
        cs.rod_deflection_matrix("rod_9z", 0.1)
    with pytest.raises(ConfigError, match="x = 1.0: must lie in"):
        cs.rod_deflection_matrix("rod_1a", 1.0)
    with pytest.raises(ConfigError, match="loop = 'closed'"):
        CoupledSystem(delta, "closed")


def test_deflection_points_any_point(delta):
    """A deflection point at midspan equals the midspan output; at the pinned end it is zero."""
    length = delta.params.geometry.rod_length
    cs = CoupledSystem(delta, "open", deflection_points=[("rod_2b", length / 2), ("rod_2b", 0.0)])
    lm = coupled_linear_model(cs, np.zeros(3))
    mid = lm.C[[lm.output_index("rod_2b.midspan_y"), lm.output_index("rod_2b.midspan_z")]]
    at = lm.C[[lm.output_index(f"rod_2b.at_{length / 2:.6g}_y"),
               lm.output_index(f"rod_2b.at_{length / 2:.6g}_z")]]
    assert np.allclose(at, mid, rtol=0, atol=1e-15) and np.max(np.abs(mid)) > 0
    root = lm.C[lm.output_index("rod_2b.at_0_y")]
    assert np.max(np.abs(root)) < 1e-12 * np.max(np.abs(mid))  # pinned end: no deflection
