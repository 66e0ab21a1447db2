"""The Delta with flexible rods: rigid limit, closure kinematics, energy conservation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from tolerances import FD_REL, LOOP_DRIFT_M

from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError
from pinflex.flexible.mechanism import FlexibleMechanism
from pinflex.params import parameters_from_dict
from pinflex.rigid.closures import closure_drift, closure_jacobian
from pinflex.rigid.model import RobotModel

POSE = np.array([0.02, -0.01, 0.01])


def _state(delta: Delta, seed: int = 0, scale_eta: float = 1e-3):
    rng = np.random.default_rng(seed)
    mech = delta.flexible
    q = delta.configuration(POSE)
    v = rng.standard_normal(mech.nv)
    eta = scale_eta * rng.standard_normal(mech.nf)
    etad = rng.standard_normal(mech.nf)
    return q, v, eta, etad


def test_zero_modes_give_back_the_rigid_model_exactly():
    """With no modes, mass, bias and closures equal Pinocchio's rigid CRBA and RNEA to 1e-14."""
    delta = Delta(parameters_from_dict({"rod": {"modes_per_plane": 0}}))
    mech = delta.flexible
    assert mech.nf == 0
    q, v, eta, etad = _state(delta)
    mass, bias, res, jac, gamma = mech.evaluate(q, v, eta, etad)
    model, data = delta.robot.model, delta.robot.model.createData()
    rigid = pin.crba(model, data, q)
    rigid = np.triu(rigid) + np.triu(rigid, 1).T
    assert np.max(np.abs(mass - rigid)) < 1e-15 * np.max(np.abs(rigid))
    nle = pin.nonLinearEffects(model, data, q, v)
    assert np.max(np.abs(bias - nle)) < 1e-14 * np.max(np.abs(nle))
    assert np.max(np.abs(jac - closure_jacobian(delta.robot, data, q))) < 1e-15
    assert np.max(np.abs(gamma - closure_drift(delta.robot, data, q, v))) < 1e-13
    assert np.max(np.abs(res)) < 1e-15
    # and the forward dynamics are Pinocchio's constraintDynamics
    tau = np.random.default_rng(5).standard_normal(mech.nv)
    a_flex, lam_flex = mech.forward(q, v, eta, etad, tau)
    a_pin, lam_pin = delta.dynamics.forward(q, v, tau)
    assert np.max(np.abs(a_flex - a_pin)) < 1e-9 * np.max(np.abs(a_pin))
    assert np.max(np.abs(lam_flex - lam_pin)) < 1e-9 * np.max(np.abs(lam_pin))


@pytest.mark.parametrize("axial", ["rigid", "elastic"])
def test_closure_jacobian_and_drift_against_central_differences(axial):
    """With eta the closure points move (foreshortening, stretch): J and gamma must follow."""
    delta = Delta(parameters_from_dict({"rod": {"axial": axial}}))
    mech = delta.flexible
    q, v, eta, etad = _state(delta)

    def residual(t):
        qt, et = pin.integrate(mech.model, q, t * v), eta + t * etad
        mech.equations(qt, v, et, etad)
        return mech.constraints(qt, v, et, etad)[0]

    mech.equations(q, v, eta, etad)
    _, jac, gamma = mech.constraints(q, v, eta, etad)
    h = 1e-6
    fd = (residual(h) - residual(-h)) / (2 * h)
    xd = np.concatenate([v, etad])
    assert np.max(np.abs(jac @ xd - fd)) < FD_REL * np.max(np.abs(fd))
    h = 1e-4  # along the straight path the accelerations are zero: phi'' = gamma
    fd2 = (residual(h) - 2 * residual(0) + residual(-h)) / h**2
    assert np.max(np.abs(gamma - fd2)) < 1e-5 * np.max(np.abs(gamma))
    if axial == "elastic":  # the axial coordinate moves the tip at first order
        assert np.max(np.abs(jac[:, mech.nv :])) > 0.1


def test_mass_matrix_is_symmetric_positive_definite():
    """The flexible mass matrix is symmetric to 1e-18 and positive definite."""
    delta = Delta()
    q, v, eta, etad = _state(delta)
    mass, _ = delta.flexible.equations(q, v, eta, etad)
    assert np.max(np.abs(mass - mass.T)) < 1e-18
    assert np.linalg.eigvalsh(mass).min() > 0.0


def _rk4(mech, q, v, eta, etad, dt):
    nv = mech.nv

    def f(q_, v_, e_, ed_):
        acc = mech.forward(q_, v_, e_, ed_, np.zeros(nv))[0]
        return acc[:nv], acc[nv:]

    def advance(k, s):
        return (pin.integrate(mech.model, q, s * k[0]), v + s * k[2], eta + s * k[1],
                etad + s * k[3])

    k1 = (v, etad, *f(q, v, eta, etad))
    s2 = advance(k1, dt / 2)
    k2 = (s2[1], s2[3], *f(*s2))
    s3 = advance(k2, dt / 2)
    k3 = (s3[1], s3[3], *f(*s3))
    s4 = advance(k3, dt)
    k4 = (s4[1], s4[3], *f(*s4))
    comb = [(a + 2 * b + 2 * c + d) / 6 for a, b, c, d in zip(k1, k2, k3, k4, strict=True)]
    return advance(comb, dt)


@pytest.mark.parametrize(
    ("axial", "youngs", "duration", "dt"),
    [("rigid", 2e9, 0.2, 1e-4), ("elastic", 2e8, 0.1, 5e-5)],
    ids=["axial-rigid", "axial-elastic"],
)
def test_free_vibration_conserves_energy_and_keeps_loops_closed(axial, youngs, duration, dt):
    """No damping, no drives, gravity on: RK4 on the manifold.

    Softened rods (E lowered 100-1000x) keep the test fast at the same physics: the
    rods bend by up to 2 mm, so the foreshortening and the two-way coupling are
    exercised far harder than on the steel robot. The energy scale is the initial
    kinetic energy (the vibration energy); gravity only adds a constant.
    """
    delta = Delta(parameters_from_dict(
        {"rod": {"axial": axial, "damping_ratio": 0.0, "youngs_modulus": youngs}}
    ))
    mech = delta.flexible
    rng = np.random.default_rng(0)
    q = delta.configuration(POSE)
    eta = np.zeros(mech.nf)
    xd = np.r_[0.05 * rng.standard_normal(mech.nv), 0.05 * rng.standard_normal(mech.nf)]
    mech.equations(q, xd[: mech.nv], eta, xd[mech.nv :])
    jac = mech.constraints(q, xd[: mech.nv], eta, xd[mech.nv :])[1]
    xd -= np.linalg.pinv(jac) @ (jac @ xd)  # consistent velocities
    v, etad = xd[: mech.nv], xd[mech.nv :]
    kinetic0, potential0 = mech.energy(q, v, eta, etad)
    worst_energy = worst_drift = 0.0
    for i in range(int(round(duration / dt))):
        q, v, eta, etad = _rk4(mech, q, v, eta, etad, dt)
        if i % 25 == 0:
            kinetic, potential = mech.energy(q, v, eta, etad)
            worst_energy = max(worst_energy, abs(kinetic + potential - kinetic0 - potential0))
            worst_drift = max(worst_drift, np.max(np.abs(mech.constraints(q, v, eta, etad)[0])))
    assert worst_energy < 1e-6 * kinetic0
    assert worst_drift < LOOP_DRIFT_M
    assert np.max(np.abs(eta)) > 1e-4  # the rods did bend


def test_flexible_link_errors():
    """A flexible link off its beam's span or axis, or no link at all, is refused."""
    urdf = Delta().robot.urdf_xml
    bad = urdf.replace('link="rod_1a" boundary', 'link="slider_1" boundary', 1)
    with pytest.raises(ConfigError, match="flexible link 'slider_1': its child joint 'rod_1b_u1' "
                       "is attached at x = -0.025 m, off the beam's span 0 <= x <= 0.213 m"):
        FlexibleMechanism(RobotModel(bad))
    bad = urdf.replace('xyz1="0.213 0.0 0.0"', 'xyz1="0.213 0.01 0.0"', 1)
    with pytest.raises(ConfigError, match="is not on its axis"):
        FlexibleMechanism(RobotModel(bad))
    bad = urdf.replace('link="rod_1a" boundary', 'link="rod_9z" boundary', 1)
    with pytest.raises(ConfigError, match="flexible link 'rod_9z' is not a link"):
        FlexibleMechanism(RobotModel(bad))
    bad = urdf.replace('axial="rigid"', 'axial="soft"', 1)
    with pytest.raises(ConfigError, match="axial='soft'"):
        FlexibleMechanism(RobotModel(bad))
    bad = urdf.replace('density="7850.0"', 'density="78500.0"', 1)
    with pytest.raises(ConfigError, match="has less mass"):
        FlexibleMechanism(RobotModel(bad))
