"""LinearModel and the analysis toolkit, each quantity against a second computation."""

from __future__ import annotations

import math
import sys

import casadi as ca
import numpy as np
import pytest
import scipy.signal

from pinflex.exceptions import ConfigError, SingularConfigurationError
from pinflex.linear.analysis import (
    HALF_POWER,
    bandwidth_hz,
    margins,
    modal_summary,
    psd,
    step_response,
)
from pinflex.linear.model import LinearModel, linearize
from pinflex.params import DeltaParameters
from pinflex.servo.loops import loop_transfer_model, lumped_linear_model

EXACT_REL = 1e-10
"""Two exact computations of one quantity in double precision [relative]."""

DENSE_REL = 1e-6
"""A quantity located on a dense grid (1e5-1e6 points) vs the root-found one [relative]."""


def _random_stable(n=6, m=2, p=3, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    a -= (np.abs(np.linalg.eigvals(a).real).max() + 0.5) * np.eye(n)
    return LinearModel(a, rng.normal(size=(n, m)), rng.normal(size=(p, n)),
                       rng.normal(size=(p, m)))


def _second_order(fn_hz=10.0, zeta=0.1):
    w = 2 * np.pi * fn_hz
    return LinearModel([[0.0, 1.0], [-w * w, -2 * zeta * w]], [[0.0], [w * w]], [[1.0, 0.0]],
                       [[0.0]], ["q", "qdot"], ["force"], ["q"])


def test_frequency_response_methods_agree_with_direct_solve():
    """Every frequency-response method equals C (sI - A)^-1 B + D by dense solve to EXACT_REL."""
    model = _random_stable()
    f = np.geomspace(0.01, 100.0, 57)
    direct = np.array([model.C @ np.linalg.solve(2j * np.pi * fk * np.eye(6) - model.A, model.B)
                       + model.D for fk in f])
    for method in ("auto", "eig", "solve"):
        h = model.frequency_response(f, method=method)
        assert h.shape == (57, 3, 2)
        assert np.abs(h - direct).max() < EXACT_REL * np.abs(direct).max()
    one = model.frequency_response(f, "u1", "y2")
    assert np.allclose(one, direct[:, 2, 1], rtol=EXACT_REL, atol=0)


def test_defective_matrix_falls_back_to_solve():
    """A Jordan-block A still gives 1 / (s + 1)^2 to 1e-13 through the solve fallback."""
    a = np.array([[-1.0, 1.0], [0.0, -1.0]])  # a Jordan block: eigenvectors are parallel
    model = LinearModel(a, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    f = np.array([0.0, 0.3, 2.0])
    s = 2j * np.pi * f
    assert np.allclose(model.frequency_response(f, "u0", "y0"), 1.0 / (s + 1.0) ** 2,
                       rtol=1e-13, atol=0)


def test_linearize_matches_central_differences():
    """The A, B, C, D of linearize equal central differences of a CasADi pendulum function."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    xdot = ca.vertcat(x[1], -9.81 * ca.sin(x[0]) - 0.3 * x[1] + u * ca.cos(x[0]))
    y = ca.vertcat(ca.sin(x[0]) * x[1], u**2)
    f = ca.Function("f", [x, u], [xdot, y])
    x0, u0 = np.array([0.4, -0.7]), np.array([0.9])
    model = linearize(f, x0, u0, ["theta", "omega"], ["torque"], ["a", "b"])
    h = 1e-6

    def jac(k_out, wrt, n):
        cols = []
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            if wrt == "x":
                plus, minus = f(x0 + e, u0)[k_out], f(x0 - e, u0)[k_out]
            else:
                plus, minus = f(x0, u0 + e)[k_out], f(x0, u0 - e)[k_out]
            cols.append((plus.full() - minus.full()).ravel() / (2 * h))
        return np.column_stack(cols)

    for got, want in ((model.A, jac(0, "x", 2)), (model.B, jac(0, "u", 1)),
                      (model.C, jac(1, "x", 2)), (model.D, jac(1, "u", 1))):
        assert np.allclose(got, want, rtol=1e-7, atol=1e-8)
    same = LinearModel.from_casadi(x, u, xdot, y, x0, u0)
    assert np.array_equal(same.A, model.A) and np.array_equal(same.D, model.D)


def test_select_and_names():
    """A selection keeps the named inputs and outputs in order; unknown names are refused."""
    model = _random_stable()
    sub = model.select(["u1"], ["y2", "y0"])
    assert sub.input_names == ("u1",) and sub.output_names == ("y2", "y0")
    assert np.array_equal(sub.C, model.C[[2, 0]])
    assert np.array_equal(sub.D, model.D[[2, 0]][:, [1]])
    assert model.select("u0").B.shape == (6, 1)
    with pytest.raises(ConfigError, match="unknown input 'u7'; the inputs are u0, u1"):
        model.select("u7")
    with pytest.raises(ConfigError, match="unknown output 'z'"):
        model.output_index("z")


def test_poles_and_modal_summary_against_closed_forms():
    """Poles and modal summary of second-order blocks give their omega_n and zeta to EXACT_REL."""
    model = _second_order(10.0, 0.1)
    poles = model.poles()
    assert poles.natural_frequencies_hz == pytest.approx([10.0, 10.0], rel=EXACT_REL)
    assert poles.damping_ratios == pytest.approx([0.1, 0.1], rel=EXACT_REL)
    a = np.zeros((5, 5))
    a[:2, :2] = _second_order(3.0, 0.02).A
    a[2:4, 2:4] = _second_order(1.0, 0.5).A
    a[4, 4] = -7.0
    summary = modal_summary(LinearModel(a, np.zeros((5, 1)), np.zeros((1, 5)), [[0.0]]))
    assert summary.frequencies_hz == pytest.approx([1.0, 3.0], rel=EXACT_REL)
    assert summary.damping_ratios == pytest.approx([0.5, 0.02], rel=EXACT_REL)
    assert summary.real_poles == pytest.approx([-7.0], rel=EXACT_REL)
    assert np.all(summary.eigenvalues.imag > 0)
    zero = LinearModel([[0.0]], [[1.0]], [[1.0]], [[0.0]]).poles()
    assert zero.natural_frequencies_hz[0] == 0.0 and math.isnan(zero.damping_ratios[0])
    with pytest.raises(ConfigError, match="square matrix"):
        modal_summary(np.zeros((2, 3)))


def test_dc_gain_exact_and_infinite():
    """dc_gain equals D - C A^-1 B; a visible integrator is refused, a hidden one is not."""
    model = _random_stable()
    want = model.D - model.C @ np.linalg.solve(model.A, model.B)
    assert np.allclose(model.dc_gain(), want, rtol=EXACT_REL, atol=0)
    integrator = LinearModel([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(SingularConfigurationError, match="DC gain from .* is infinite"):
        integrator.dc_gain("u0", "y0")
    # an integrator that the output does not see (the rotor angle behind a speed output)
    hidden = LinearModel([[-2.0, 0.0], [1.0, 0.0]], [[1.0], [0.0]], [[3.0, 0.0]], [[0.0]])
    assert hidden.dc_gain("u0", "y0") == pytest.approx(1.5, rel=EXACT_REL)


def test_conversions():
    """The scipy and python-control conversions give the same frequency response to 1e-9."""
    model = _random_stable(m=1, p=1)
    f = np.geomspace(0.1, 10.0, 9)
    w, h_sc = scipy.signal.freqresp(model.to_scipy(), w=2 * np.pi * f)
    assert np.allclose(h_sc, model.frequency_response(f, "u0", "y0"), rtol=1e-9, atol=0)
    sys_ct = model.to_control()
    assert sys_ct.input_labels == ["u0"] and sys_ct.output_labels == ["y0"]
    h_ct = sys_ct(2j * np.pi * f)
    assert np.allclose(np.ravel(h_ct), model.frequency_response(f, "u0", "y0"), rtol=1e-9)


def test_to_control_names_the_extra_when_missing(monkeypatch):
    """Without python-control, to_control names the pinflex[control] extra."""
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=r"pip install 'pinflex\[control\]'"):
        _random_stable().to_control()


def test_constructor_validates():
    """Inconsistent shapes, bad names, non-finite entries and bad methods are refused."""
    with pytest.raises(ConfigError, match="inconsistent shapes A"):
        LinearModel(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), [[0.0]])
    with pytest.raises(ConfigError, match="state_names: expected 2 names, got 1"):
        LinearModel(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), [[0.0]], ["a"])
    with pytest.raises(ConfigError, match="names must be unique"):
        LinearModel(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), [[0.0]], ["a", "a"])
    with pytest.raises(ConfigError, match="A has non-finite entries"):
        LinearModel([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ConfigError, match="method = 'fast'"):
        _random_stable().frequency_response([1.0], method="fast")
    with pytest.raises(ConfigError, match="linearize needs a casadi.Function"):
        linearize(lambda x: x)  # type: ignore[arg-type]


# ------------------------------------------------------------------ analysis
def _dense_first_crossing(h, level, f):
    mag = np.abs(h(f))
    k = np.flatnonzero(mag < level)[0]
    # linear interpolation of the crossing in log f
    t = (mag[k - 1] - level) / (mag[k - 1] - mag[k])
    return math.exp(math.log(f[k - 1]) + t * (math.log(f[k]) - math.log(f[k - 1])))


def test_bandwidth_first_order_closed_form_and_dense_sampling():
    """Bandwidth: 1 / (2 pi tau) for a first-order lag, the dense -3 dB crossing for the servo."""
    tau = 0.01
    first = LinearModel([[-1 / tau]], [[1 / tau]], [[1.0]], [[0.0]])
    assert bandwidth_hz(first) == pytest.approx(1 / (2 * np.pi * tau), rel=1e-12)
    p = DeltaParameters()
    model = lumped_linear_model(p, "velocity").select("speed_ref_1", "motor_speed_1")
    bw = bandwidth_hz(model)
    h = lambda f: model.frequency_response(f)[:, 0, 0]  # noqa: E731
    dense = _dense_first_crossing(h, HALF_POWER, np.geomspace(1.0, 1e4, 400001))
    assert bw == pytest.approx(dense, rel=DENSE_REL)
    assert bandwidth_hz(h, dc_gain=1.0) == pytest.approx(bw, rel=1e-12)
    with pytest.raises(ConfigError, match="stays above -3 dB"):
        bandwidth_hz(first, f_max_hz=1.0)
    with pytest.raises(ConfigError, match="name the input and the output"):
        bandwidth_hz(lumped_linear_model(p, "velocity"))
    with pytest.raises(ConfigError, match="DC gain is zero"):
        bandwidth_hz(h, dc_gain=0.0)


def test_margins_closed_form():
    """L = K / (s (s + 1) (s + 2)): phase crossover at sqrt(2) rad/s, GM = 6/K."""
    k = 1.5
    model = LinearModel([[0, 1, 0], [0, 0, 1], [0, -2, -3]], [[0], [0], [k]], [[1, 0, 0]],
                        [[0.0]])
    m = margins(model)
    assert m.phase_crossover_hz == pytest.approx(math.sqrt(2) / (2 * np.pi), rel=1e-10)
    assert m.gain_margin == pytest.approx(6.0 / k, rel=1e-10)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(6.0 / k), rel=1e-10)
    wc = 2 * np.pi * m.gain_crossover_hz
    assert abs(k / (1j * wc * (1j * wc + 1) * (1j * wc + 2))) == pytest.approx(1.0, rel=1e-10)
    assert m.phase_margin_deg == pytest.approx(
        180 - 90 - math.degrees(math.atan(wc) + math.atan(wc / 2)), rel=1e-9)


def test_margins_report_the_worst_of_several_crossings():
    """A loop with a resonance that crosses |L| = 1 three times; callable interface."""
    w0, zeta = 2 * np.pi * 50.0, 0.01

    def loop(f):
        s = 2j * np.pi * np.asarray(f)
        return 30.0 / (s + 1.0) * (s**2 + 2 * 0.3 * w0 * s + w0**2) / (
            s**2 + 2 * zeta * w0 * s + w0**2)

    m = margins(loop)
    f = np.geomspace(1e-3, 1e6, 2_000_001)
    h = loop(f)
    mag = np.abs(h)
    phase = np.degrees(np.unwrap(np.angle(h)))
    cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)))
    assert cross.size >= 3
    pms = (phase[cross] + 360.0) % 360.0 - 180.0
    worst = cross[np.argmin(np.abs(pms))]
    assert m.gain_crossover_hz == pytest.approx(f[worst], rel=1e-5)
    assert m.phase_margin_deg == pytest.approx(pms[np.argmin(np.abs(pms))], abs=0.01)


@pytest.mark.parametrize("loop", ["velocity", "position"])
def test_servo_margins_against_dense_sampling_and_stability_boundary(loop):
    """Gain crossover and margins equal a dense frequency sweep (phase margin to 0.01 deg)."""
    p = DeltaParameters()
    lt = loop_transfer_model(p, loop)
    m = margins(lt)
    f = np.geomspace(0.01, 1e4, 600001)
    h = lt.frequency_response(f)[:, 0, 0]
    k = np.argmin(np.abs(np.abs(h) - 1.0))
    assert m.gain_crossover_hz == pytest.approx(f[k], rel=DENSE_REL * 30)
    pm_dense = 180.0 + np.degrees(np.unwrap(np.angle(h)))[k]
    assert m.phase_margin_deg == pytest.approx(pm_dense, abs=0.01)
    if loop == "position":
        phase = np.degrees(np.unwrap(np.angle(h)))
        kp = np.argmin(np.abs(phase + 180.0))
        assert m.phase_crossover_hz == pytest.approx(f[kp], rel=DENSE_REL * 30)
        assert m.gain_margin == pytest.approx(1 / abs(h[kp]), rel=1e-4)
        # k_pp times the gain margin puts a closed-loop pair on the imaginary axis at f_pc
        edge = p.with_values(**{"control.kpp": p.control.kpp * m.gain_margin})
        lam = lumped_linear_model(edge, "position").poles().eigenvalues
        j = np.argmax(lam.real)
        assert abs(lam[j].real) < 1e-7 * abs(lam[j])
        assert abs(lam[j].imag) / (2 * np.pi) == pytest.approx(m.phase_crossover_hz, rel=1e-8)
    else:
        assert m.gain_margin == math.inf and math.isnan(m.phase_crossover_hz)


def test_step_response_exact():
    """Step responses equal the first-order closed form to 1e-12 and scipy's for the servo model."""
    tau = 0.05
    first = LinearModel([[-1 / tau]], [[2 / tau]], [[1.0]], [[0.5]], ["x"], ["u"], ["y"])
    t = np.linspace(0, 0.3, 31)
    y = step_response(first, t, "u", "y", amplitude=3.0)
    assert np.allclose(y, 3.0 * (2 * (1 - np.exp(-t / tau)) + 0.5), rtol=1e-12, atol=1e-13)
    uneven = np.array([0.0, 0.01, 0.011, 0.2])
    assert np.allclose(step_response(first, uneven, "u", "y"),
                       2 * (1 - np.exp(-uneven / tau)) + 0.5, rtol=1e-12)
    model = lumped_linear_model(DeltaParameters(), "position")
    t = np.linspace(0.0, 2.0, 2001)
    ys = step_response(model, t, "position_ref_1", "slider_1")
    _, y_sc = scipy.signal.step(model.select("position_ref_1", "slider_1").to_scipy(), T=t)
    assert np.abs(ys - y_sc).max() < 1e-6
    assert ys[-1] == pytest.approx(model.dc_gain("position_ref_1", "slider_1"), rel=1e-5)
    assert step_response(model, t[:3], "position_ref_1").shape == (3, model.C.shape[0])
    with pytest.raises(ConfigError, match="non-decreasing"):
        step_response(first, [0.0, 0.2, 0.1], "u")


def test_psd_levels():
    """White-noise PSD is 2 sigma^2 / fs to 2 %; a sine peaks at its frequency; Parseval holds."""
    rng = np.random.default_rng(4)
    fs, sigma = 1000.0, 0.3
    noise = rng.normal(scale=sigma, size=200_000)
    f, p = psd(noise, fs, nperseg=1024)
    assert np.mean(p[5:-5]) == pytest.approx(2 * sigma**2 / fs, rel=0.02)
    t = np.arange(20_000) / fs
    f, p = psd(np.sin(2 * np.pi * 125.0 * t), fs, nperseg=2000)
    assert f[np.argmax(p)] == pytest.approx(125.0)
    # Parseval: the integral of the PSD is the variance
    assert np.trapezoid(p, f) == pytest.approx(0.5, rel=0.01)
    with pytest.raises(ConfigError, match="at least 2 samples"):
        psd([1.0], fs)
    with pytest.raises(ConfigError, match="sample_rate_hz = -1.0 must be positive"):
        psd(noise[:10], -1.0)
    with pytest.raises(ConfigError, match="non-finite samples"):
        psd([1.0, np.nan, 2.0], fs)
