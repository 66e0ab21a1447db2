"""The SX mechanism (Pinocchio bridge) against the numeric Pinocchio path."""

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from pinflex.exceptions import ConfigError
from pinflex.flexible.symbolic_model import SymbolicMechanism

BRIDGE_REL = 1e-12
"""Same equations, two evaluation orders: agreement to rounding (~1e-15 observed)."""


@pytest.fixture(scope="module")
def sym(delta):
    """The symbolic CasADi model of the reference Delta's flexible mechanism."""
    return SymbolicMechanism(delta.flexible)


def _state(delta, seed):
    rng = np.random.default_rng(seed)
    q = delta.configuration(np.array([0.02, -0.01, 0.03])) + 1e-3 * rng.standard_normal(21)
    eta = 1e-4 * rng.standard_normal(24)
    v = rng.standard_normal(21)
    etad = 0.01 * rng.standard_normal(24)
    return q, eta, v, etad


@pytest.mark.parametrize("seed", [0, 1])
def test_equations_match_flexible_mechanism(delta, sym, seed):
    """The symbolic M, h, phi, J, gamma equal the numeric mechanism's to BRIDGE_REL."""
    q, eta, v, etad = _state(delta, seed)
    ref = delta.flexible.evaluate(q, v, eta, etad)
    out = [np.array(o) for o in sym.function(q, eta, v, etad)]
    for name, a, b in zip(("M", "h", "phi", "J", "gamma"), ref, out, strict=True):
        b = b.reshape(a.shape)
        scale = max(np.max(np.abs(a)), 1e-300)
        # phi is a difference of ~0.2 m positions: rounding of those, not of phi
        tol = BRIDGE_REL * (1.0 if name == "phi" else scale)
        assert np.max(np.abs(a - b)) <= tol, name


def test_energy_matches(delta, sym):
    """Symbolic kinetic and potential energies equal the numeric ones to BRIDGE_REL."""
    q, eta, v, etad = _state(delta, 2)
    t_ref, v_ref = delta.flexible.energy(q, v, eta, etad)
    t, vp = (float(x) for x in sym.energy_function(q, eta, v, etad))
    assert t == pytest.approx(t_ref, rel=BRIDGE_REL)
    assert vp == pytest.approx(v_ref, rel=BRIDGE_REL)


def test_drift_is_second_derivative_of_closure(delta, sym):
    """Drift gamma = d2phi/dt2 - J xdd along x(t) = x + t xd (xdd = 0), by central difference."""
    q, eta, v, etad = _state(delta, 3)
    h = 1e-4
    phi = [np.array(sym.function(q + k * h * v, eta + k * h * etad, v, etad)[2]).ravel()
           for k in (-1, 0, 1)]
    second = (phi[0] - 2 * phi[1] + phi[2]) / h**2
    gamma = np.array(sym.function(q, eta, v, etad)[4]).ravel()
    assert np.max(np.abs(second - gamma)) <= 1e-6 * np.max(np.abs(gamma))


def test_multi_dof_joint_rejected():
    """A free-flyer joint is refused: one-dof joints only."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    with pytest.raises(ConfigError, match="'base'.*1-dof joints only"):
        SymbolicMechanism(SimpleNamespace(model=model))
