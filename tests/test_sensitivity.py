"""Exact eigenvalue sensitivities (pinflex.calibration.sensitivity) against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from elastic_modes import assert_exact_matches_differences, elastic_modes, exact_sensitivity

from pinflex.calibration.fit import (
    TUBE_AT_FIXED_MASS,
    parameter_value,
    sensitivities,
    sensitivity_methods,
    with_parameters,
)
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters

DRIVE_KEYS = ("drive.gear_stiffness", "drive.gear_ratio", "drive.transmission",
              "drive.rotor_inertia")
"""The gearbox/rotor keys: they enter only the gearbox/rotor entries of the matrices."""

UNSEEN_KEYS = ("drive.winding_inductance", "drive.winding_resistance", "drive.supply_voltage",
               "drive.torque_constant", "drive.friction", "drive.max_current",
               "drive.max_motor_speed", "rod.damping_ratio", "control.kpp", "control.kpv",
               "control.tiv")
"""Keys outside the undamped mechanical subsystem."""

EXACT_KEYS = DRIVE_KEYS + ("rod.youngs_modulus", TUBE_AT_FIXED_MASS, "platform.mass",
                           "slider.mass") + UNSEEN_KEYS
"""The linear Delta's keys with exact sensitivities (found on its robot model)."""

BASE = with_parameters(DeltaParameters(), {TUBE_AT_FIXED_MASS: 5.15e-3})
"""A tube rod (off the solid-rod bound, so that differences in D are central)."""

AXIAL = BASE.with_values(**{"rod.axial": "elastic"})
"""The same with the rods' axial stretch mode elastic (EA/L)."""

DISC_INERTIA = BASE.with_values(**{"platform.inertia": [2e-3, 2e-3, 3e-3]})
"""An explicit platform inertia (~8x the thin disc's): only the mass part then scales with
platform.mass (scaling the inertia too would be off by ~1e-5 here, 10x the tolerance)."""

HOME = (0.0, 0.0, 0.0)
OFF_CENTRE = (0.03, -0.02, 0.0)
"""An off-centre pose [m] well inside the workspace (the equilibrium converges in 2 steps)."""

STEP = 1e-4
"""Relative step of the central differences."""

FREQUENCY_TOLERANCE = 1e-6
"""|exact - central difference| of d ln f / d ln p, relative to the largest over the modes.
Truncation (h^2/6) f'''/f' is ~1e-9 at h = 1e-4 (measured: below 1e-8 for D, whose
d ln f / d ln D ~ 3.7 is the most curved), round-off eps * (f_max / f) / h ~ 1e-9; the
terms of the exact formula that a wrong implementation would drop are larger: the
equilibrium shift and the -2 mu^T J' phi term each move d w^2 / dE by ~4e-4."""

SHIFT_TOLERANCE = 1e-6
"""|exact - central difference| of d x / d ln p per block, relative to its largest entry,
on top of the round-off floor below (truncation ~h^2 = 1e-8, measured <= 6e-7)."""

SHIFT_NOISE = 1e-14
"""Relative precision of an equilibrium (Newton stops at ~4e-15 N, a few ulp of q, eta,
lambda, f). Differenced with step 2h it is a floor of SHIFT_NOISE * |value| / (2 h) on
d x / d ln p: it dominates the q block for E (the sliders move by ~5e-9 m per unit ln E)."""

PATH_TOLERANCE = 1e-8
"""Exact vs the matrix-difference fallback (both on the platform-z modes), relative to the
largest derivative: the fallback's O(h^2) truncation at RELATIVE_STEP = 1e-4 is small as the
matrices are nearly linear in these keys (measured <= 2e-10)."""


_model = elastic_modes
_exact = exact_sensitivity


def _perturbed(params: DeltaParameters, key: str, sign: float, pose: tuple[float, ...]):
    x = parameter_value(params, key)
    return _model(with_parameters(params, {key: x + sign * STEP * x}), pose)


CASES = (
    [(BASE, HOME, key) for key in DRIVE_KEYS + ("rod.youngs_modulus", TUBE_AT_FIXED_MASS)]
    + [(BASE, OFF_CENTRE, key) for key in ("rod.youngs_modulus", TUBE_AT_FIXED_MASS,
                                           "platform.mass", "slider.mass")]
    + [(AXIAL, OFF_CENTRE, key) for key in ("rod.youngs_modulus", TUBE_AT_FIXED_MASS,
                                            "platform.mass")]
    + [(DISC_INERTIA, OFF_CENTRE, "platform.mass")]
)
SHIFT_CASES = [c for c in CASES if c[1] == OFF_CENTRE]


def _case_id(case) -> str:
    params, pose, key = case
    robot = {id(BASE): "tube", id(AXIAL): "axial", id(DISC_INERTIA): "inertia"}[id(params)]
    return f"{robot}-{'home' if pose == HOME else 'off'}-{key}"


@pytest.mark.parametrize("case", CASES, ids=_case_id)
def test_exact_frequency_sensitivities_match_differences_of_the_frequencies(case):
    """Exact d f / d p of every elastic mode against differences of rebuilt robots."""
    assert_exact_matches_differences(*case, STEP, FREQUENCY_TOLERANCE)


@pytest.mark.parametrize("case", SHIFT_CASES, ids=_case_id)
def test_equilibrium_shift_matches_differences_of_the_equilibrium(case):
    """(x', lambda', f') by the implicit function theorem against rebuilt equilibria."""
    params, pose, key = case
    x = parameter_value(params, key)
    es = _exact(params, pose)
    shift = es.total_derivatives(key).shift
    eq, eq_p, eq_m = (_model(params, pose)[1], _perturbed(params, key, 1.0, pose)[1],
                      _perturbed(params, key, -1.0, pose)[1])
    nv = es.nv
    blocks = [(shift.dx[:nv], "q"), (shift.dx[nv:], "eta"),
              (shift.constraint_forces, "constraint_forces"),
              (shift.actuator_forces, "actuator_forces")]
    for exact, name in blocks:
        value, plus, minus = (getattr(e, name) for e in (eq, eq_p, eq_m))
        fd_ln = (plus - minus) / (2.0 * STEP)  # d / d ln p
        floor = SHIFT_NOISE * np.max(np.abs(value)) / (2.0 * STEP)
        tol = SHIFT_TOLERANCE * np.max(np.abs(exact * x)) + floor
        assert np.max(np.abs(exact * x - fd_ln)) < tol, name


def test_the_equilibrium_does_not_depend_on_the_drive_keys():
    """Drive keys: zero equilibrium shift, exactly, and bit-identical rebuilt equilibria."""
    es = _exact(BASE, HOME)
    eq = _model(BASE, HOME)[1]
    for key in DRIVE_KEYS:
        assert not np.any(es.partials(key).force)
        shift = es.total_derivatives(key).shift
        assert not np.any(shift.dx) and not np.any(shift.constraint_forces)
        for sign in (1.0, -1.0):
            other = _perturbed(BASE, key, sign, HOME)[1]
            for name in ("q", "eta", "constraint_forces", "actuator_forces"):
                assert np.array_equal(getattr(other, name), getattr(eq, name)), (key, name)


def test_the_linearized_equilibrium_holds_along_the_shift():
    """The forward derivative of the static terms along the shift balances dg/dp (E, mass)."""
    es = _exact(BASE, OFF_CENTRE)
    for key in ("rod.youngs_modulus", "platform.mass"):
        part = es.partials(key)
        shift = es.total_derivatives(key).shift
        fwd = es.static_derivative(shift.dx, shift.constraint_forces)
        balance = fwd.gradient + part.force - es.selection @ shift.actuator_forces
        assert np.max(np.abs(balance)) < 1e-9 * np.max(np.abs(part.force))
        size = max(np.max(np.abs(shift.dx)), np.max(np.abs(shift.constraint_forces)),
                   np.max(np.abs(shift.actuator_forces)))  # KKT solve: ~cond * eps
        assert np.max(np.abs(fwd.residual)) < 1e-10 * size  # closures stay closed
        assert np.max(np.abs(fwd.position)) < 1e-10 * size  # the pose stays held


def test_exact_and_matrix_difference_paths_agree():
    """calibration.sensitivities: exact path vs the matrix central differences (fallback)."""
    keys = [TUBE_AT_FIXED_MASS, "platform.mass"]
    f_exact, d_exact = sensitivities(BASE, keys, OFF_CENTRE)
    f_fd, d_fd = sensitivities(BASE, keys, OFF_CENTRE, exact=False)
    assert np.array_equal(f_exact, f_fd)
    scale = np.max(np.abs(d_exact), axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(d_exact - d_fd) / scale) < PATH_TOLERANCE


def test_methods_and_errors():
    """Which keys are exact; partials of another key are a ConfigError naming it."""
    from pinflex.calibration.keys import float_keys

    keys = [*float_keys(BASE), TUBE_AT_FIXED_MASS]
    methods = sensitivity_methods(BASE, keys)
    assert {k for k, m in methods.items() if m == "exact"} == set(EXACT_KEYS)
    assert methods["geometry.rod_spacing"] == "central differences"
    assert set(sensitivity_methods(BASE, EXACT_KEYS, exact=False).values()) == {
        "central differences"}
    with pytest.raises(ConfigError, match="geometry.rod_spacing"):
        _exact(BASE, HOME).partials("geometry.rod_spacing")


def test_keys_outside_the_mechanical_subsystem_do_not_move_its_modes():
    """UNSEEN_KEYS: a 20 % change leaves every mechanical mode unchanged; exact zeros.

    (The mechanical matrices do not depend on them, so the modes are bit-identical.)
    """
    from pinflex.calibration.fit import platform_z_modes

    f0 = platform_z_modes(BASE, OFF_CENTRE).frequencies_hz
    for key in UNSEEN_KEYS:
        changed = with_parameters(BASE, {key: 1.2 * parameter_value(BASE, key)})
        assert np.array_equal(platform_z_modes(changed, OFF_CENTRE).frequencies_hz, f0), key
    _, dfdp = sensitivities(BASE, list(UNSEEN_KEYS), OFF_CENTRE)
    assert np.all(dfdp == 0.0)
