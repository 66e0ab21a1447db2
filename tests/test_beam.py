"""Euler-Bernoulli modes: characteristic roots, orthogonality, boundary conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pinflex.exceptions import ConfigError
from pinflex.flexible.beam import (
    BeamModes,
    Boundary,
    ExplicitSection,
    SolidCircle,
    Tube,
    characteristic_roots,
)

ROOT_RTOL = 1e-8  # the tabulated roots carry 16 significant digits
ORTHO_TOL = 1e-10  # Gauss quadrature of the products: rounding only
STIFF_RTOL = 1e-9  # k_n = EI int Y''^2 against m_n omega_n^2
BC_TOL = 1e-9  # boundary values, scaled by beta^k, modes up to 20
# docs/spec/reference-delta.md quotes 3 decimals: half a unit of the last digit
ROD_FREQ_ATOL_HZ = 5e-4

TABLE = {
    "clamped-free": [1.875104068711961, 4.694091132974175, 7.854757438237613, 10.99554073487547],
    "clamped-clamped": [4.730040744862704, 7.853204624095838, 10.99560783800167],
    "free-free": [4.730040744862704, 7.853204624095838, 10.99560783800167],
    "clamped-pinned": [3.926602312047919, 7.068582745628732, 10.21017612281303],
    "pinned-pinned": [math.pi, 2 * math.pi, 3 * math.pi, 4 * math.pi],
}
END_ORDERS = {"clamped": (0, 1), "pinned": (0, 2), "free": (2, 3)}


@pytest.mark.parametrize("boundary", sorted(TABLE))
def test_roots_match_table(boundary: str) -> None:
    """Roots match table."""
    expected = np.array(TABLE[boundary])
    roots = characteristic_roots(boundary, len(expected))
    np.testing.assert_allclose(roots, expected, rtol=ROOT_RTOL, atol=0)


def test_roots_asymptotics_high_modes() -> None:
    """Clamped-free roots approach (2n - 1) pi / 2 and stay in order for many modes."""
    roots = characteristic_roots("clamped-free", 60)
    assert np.all(np.diff(roots) > 2.8)
    np.testing.assert_allclose(roots[10:], (2 * np.arange(11, 61) - 1) * math.pi / 2, atol=1e-12)


@pytest.mark.parametrize("boundary", [b.value for b in Boundary])
def test_orthogonality_and_modal_stiffness(boundary: str) -> None:
    """Orthogonality and modal stiffness."""
    modes = BeamModes(0.7, 2.3, 5.1, boundary, 20)
    L = modes.length
    np.testing.assert_allclose(modes.gram(0, 0) / L, np.eye(20), atol=ORTHO_TOL)
    curv = modes.gram(2, 2) / (L * modes.beta[:, None] ** 2 * modes.beta[None, :] ** 2)
    np.testing.assert_allclose(curv, np.eye(20), atol=ORTHO_TOL)
    np.testing.assert_allclose(modes.modal_mass, modes.rho_a * L, rtol=1e-12)
    k_expected = modes.modal_mass * modes.omega_rad_s**2
    np.testing.assert_allclose(modes.modal_stiffness, k_expected, rtol=STIFF_RTOL)


@pytest.mark.parametrize("boundary", [b.value for b in Boundary])
def test_boundary_conditions_hold(boundary: str) -> None:
    """Boundary conditions hold."""
    modes = BeamModes(1.3, 1.0, 1.0, boundary, 20)
    left, right = Boundary(boundary).ends
    for x, end in ((0.0, left), (modes.length, right)):
        for k in END_ORDERS[end]:
            scaled = modes.shapes(x, k) / modes.beta**k
            np.testing.assert_allclose(scaled, 0.0, atol=BC_TOL, err_msg=f"{end} order {k}")


def test_shapes_satisfy_the_beam_equation() -> None:
    """Y'''' = beta^4 Y, checked by a central difference of Y''' (mode 15)."""
    modes = BeamModes(1.0, 1.0, 1.0, "clamped-free", 15)
    x = np.linspace(0.1, 0.9, 7)
    h = 1e-5
    d4 = (modes.shapes(x + h, 3) - modes.shapes(x - h, 3)) / (2 * h)
    np.testing.assert_allclose(d4 / modes.beta[:, None] ** 4, modes.shapes(x), atol=1e-5)


def test_derivatives_against_finite_differences() -> None:
    """Derivatives against finite differences."""
    modes = BeamModes(2.0, 1.0, 1.0, "clamped-pinned", 6)
    x = np.linspace(0.05, 1.95, 11)
    h = 1e-6
    for k in range(3):
        fd = (modes.shapes(x + h, k) - modes.shapes(x - h, k)) / (2 * h)
        scale = 1e-6 * modes.beta[-1] ** (k + 1)
        np.testing.assert_allclose(fd, modes.shapes(x, k + 1), rtol=1e-6, atol=scale)


def test_stable_form_matches_textbook_form_for_low_modes() -> None:
    """Stable form matches textbook form for low modes."""
    modes = BeamModes(1.0, 1.0, 1.0, "clamped-free", 3)
    x = np.linspace(0.0, 1.0, 9)
    for n, z in enumerate(modes.beta_l):
        sigma = (math.cosh(z) + math.cos(z)) / (math.sinh(z) + math.sin(z))
        ref = np.cosh(z * x) - np.cos(z * x) - sigma * (np.sinh(z * x) - np.sin(z * x))
        np.testing.assert_allclose(modes.shapes(x)[n], ref, atol=1e-12)
    assert modes.shapes(1.0)[0] == pytest.approx(2.0, rel=1e-12)


def test_free_free_rigid_modes() -> None:
    """Free free rigid modes."""
    modes = BeamModes(1.5, 1.0, 1.0, "free-free", 3, include_rigid=True)
    assert modes.n_modes == 5 and list(modes.rigid) == [True, True, False, False, False]
    assert np.all(modes.omega_rad_s[:2] == 0.0)
    np.testing.assert_allclose(modes.gram(0, 0) / 1.5, np.eye(5), atol=ORTHO_TOL)
    np.testing.assert_allclose(modes.modal_stiffness[:2], 0.0, atol=1e-14)
    np.testing.assert_allclose(modes.shapes([0.0, 0.75, 1.5])[1], [-math.sqrt(3), 0, math.sqrt(3)])


def test_reference_rod_frequencies() -> None:
    """docs/spec/reference-delta.md: pinned-pinned rod bending at 215.668 Hz and 862.673 Hz."""
    m, L, rho, E = 0.032, 0.213, 7850.0, 2e11
    area = m / (rho * L)
    section = SolidCircle(math.sqrt(4 * area / math.pi))
    modes = BeamModes(L, rho * section.area, E * section.iz, "pinned-pinned", 2)
    np.testing.assert_allclose(modes.freq_hz, [215.668, 862.673], rtol=0, atol=ROD_FREQ_ATOL_HZ)
    # closed form f_n = (n pi / L)^2 sqrt(EI / rhoA) / 2 pi, to rounding
    closed = (np.arange(1, 3) * math.pi / L) ** 2 * math.sqrt(E * section.iz / (rho * area))
    np.testing.assert_allclose(modes.freq_hz, closed / (2 * math.pi), rtol=1e-14)


def test_sections() -> None:
    """Sections."""
    d = 0.01
    s = SolidCircle(d)
    assert s.area == pytest.approx(math.pi * d**2 / 4) and s.polar == pytest.approx(2 * s.iy)
    t = Tube(0.02, 0.01)
    assert t.area == pytest.approx(math.pi * (0.02**2 - 0.01**2) / 4)
    assert t.iz == pytest.approx(math.pi * (0.02**4 - 0.01**4) / 64)
    e = ExplicitSection(1e-4, 2e-9, 3e-9)
    assert e.polar == pytest.approx(5e-9)


@pytest.mark.parametrize(
    ("factory", "key"),
    [
        (lambda: SolidCircle(-1.0), "section.diameter"),
        (lambda: Tube(0.01, 0.02), "section.inner"),
        (lambda: ExplicitSection(1e-4, 0.0, 1e-9), "section.iy"),
        (lambda: ExplicitSection(1e-4, 1e-9, 1e-9, polar=float("nan")), "section.polar"),
        (lambda: BeamModes(1.0, 1.0, 1.0, "hinged-free", 2), "boundary"),
        (lambda: BeamModes(0.0, 1.0, 1.0, "clamped-free", 2), "length"),
        (lambda: BeamModes(1.0, 1.0, 1.0, "clamped-free", -1), "n_modes"),
        (lambda: BeamModes(1.0, 1.0, 1.0, "clamped-free", 2, include_rigid=True), "include_rigid"),
        (lambda: BeamModes(1.0, 1.0, 1.0, "clamped-free", 2).shapes(0.5, 4), "derivative"),
    ],
)
def test_invalid_input_names_the_key(factory, key: str) -> None:
    """Invalid input names the key."""
    with pytest.raises(ConfigError) as info:
        factory()
    assert info.value.key == key
