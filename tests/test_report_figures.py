"""The report's figure functions return their ``Figure``; saving is the runner's step.

Each function gets small synthetic inputs (second-order responses in closed form)
and is checked for what it draws: the axes, the curves (their data against the
input, computed here independently) and the marks; the PNG the report writes from
a returned figure is checked for its size and content.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from pinflex.linear.analysis import Margins
from pinflex.motion.shaping import SensitivityCurve
from pinflex.plotting import save_figure
from pinflex.report import figures
from pinflex.report.studies import (
    GainSet,
    LoopResponse,
    PlatformFRF,
    Resonance,
    Spectrum,
    StepResult,
    Sweep,
)

F = np.geomspace(1.0, 2000.0, 120)
"""Frequencies of the synthetic responses [Hz]."""

SETS = (GainSet("A", {"control.kpv": 2.0}), GainSet("B", {"control.kpv": 4.0}))

PAPER = {"20-sim": [300.0, 620.0], "ADAMS": [310.0, 640.0]}


def second_order(f: np.ndarray, fn: float, zeta: float) -> np.ndarray:
    """``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` at ``s = 2 pi j f``."""
    s, w = 2j * np.pi * f, 2.0 * np.pi * fn
    return w**2 / (s**2 + 2.0 * zeta * w * s + w**2)


def phase_deg(h: np.ndarray) -> np.ndarray:
    """Unwrapped phase [deg] along ascending frequency (``F`` is ascending)."""
    return np.degrees(np.unwrap(np.angle(h)))


def platform(gains: GainSet | None, fn: float) -> PlatformFRF:
    """A platform FRF with two resonances, at fn and 2 fn [Hz], read off where |H| peaks."""
    h = 1e-6 * (second_order(F, fn, 0.02) + 0.5 * second_order(F, 2.0 * fn, 0.03))
    k = int(np.argmax(np.abs(h)))
    return PlatformFRF(gains, "position", F, h, (
        Resonance(fn, 0.02, float(F[k]), float(np.abs(h[k])), 30.0),
        Resonance(2.0 * fn, 0.03, 2.0 * fn, 1e-6, 20.0)))


def lines(ax) -> list:
    """The curves of ``ax`` (reference lines from axvline/axhline included)."""
    return list(ax.get_lines())


def test_loop_frequency_responses():
    """Figures 14, 17: magnitude [dB] and phase per set, bandwidth marks, the -3 dB line."""
    margins = Margins(10.0, 20.0, 45.0, 100.0, 300.0)
    data = [LoopResponse(g, "velocity", F, second_order(F, fn, 0.5), 1.2 * fn, 1.0, margins)
            for g, fn in zip(SETS, (100.0, 200.0), strict=True)]
    fig = figures.loop_frequency_responses(data, "Figure 14")
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    ax_m, ax_p = fig.axes
    assert len(lines(ax_m)) == 2 * len(data) + 1 and len(lines(ax_p)) == len(data)
    np.testing.assert_allclose(lines(ax_m)[0].get_ydata(),
                               20.0 * np.log10(np.abs(data[0].response)), rtol=1e-12)
    np.testing.assert_allclose(lines(ax_p)[1].get_ydata(), phase_deg(data[1].response),
                               atol=1e-9)
    assert lines(ax_m)[1].get_xdata()[0] == pytest.approx(data[0].bandwidth_hz)
    assert ax_m.get_title() == "Figure 14" and ax_m.get_xscale() == "log"


def test_step_responses():
    """Figures 15, 18: one curve per set over time [ms], the final value, cut after settling."""
    t = np.linspace(0.0, 0.05, 400)
    data = [StepResult(g, "velocity", "motor_speed_1", t,
                       1.0 - np.exp(-0.3 * w * t) * np.cos(w * t), 1.0, 2e-3, 0.02, 10.0)
            for g, w in zip(SETS, (300.0, 600.0), strict=True)]
    fig = figures.step_responses(data, "Figure 15", "speed / step [-]")
    (ax,) = fig.axes
    assert len(lines(ax)) == len(data) + 1
    np.testing.assert_array_equal(lines(ax)[0].get_xdata(), 1e3 * t)
    np.testing.assert_array_equal(lines(ax)[1].get_ydata(), data[1].response)
    assert ax.get_xlim() == pytest.approx((0.0, 1.5 * 20.0))  # 1.5 x the slowest settling
    assert ax.get_ylabel() == "speed / step [-]" and ax.get_legend() is not None


def test_step_spectra():
    """Figures 16, 19: each PSD on log axes with its resonance marked."""
    data = [Spectrum(g.label, F, np.abs(second_order(F, fn, 0.05)) ** 2, fn, 100.0)
            for g, fn in zip(SETS, (150.0, 300.0), strict=True)]
    fig = figures.step_spectra(data, "Figure 16", "1/Hz")
    (ax,) = fig.axes
    assert len(lines(ax)) == 2 * len(data)
    np.testing.assert_array_equal(lines(ax)[2].get_ydata(), data[1].density)
    assert (lines(ax)[3].get_xdata()[0], lines(ax)[3].get_ydata()[0]) == (300.0, 100.0)
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "PSD [1/Hz]"


def test_sweep_signal():
    """Figure 20: the force and the response [um], the instantaneous frequency on top."""
    t = np.linspace(0.0, 1.0, 500)
    force = np.sin(2.0 * np.pi * (10.0 * t + 200.0 * t**2))
    fig = figures.sweep_signal(Sweep(t, force, 1e-6 * force, 10.0, 410.0, 1.0))
    ax_f, ax_z = fig.axes[:2]
    np.testing.assert_array_equal(lines(ax_f)[0].get_ydata(), force)
    np.testing.assert_allclose(lines(ax_z)[0].get_ydata(), force, rtol=1e-12)  # in um
    assert ax_z.get_ylabel() == "displacement [um]"
    assert any(a.get_xlabel() == "instantaneous frequency [Hz]" for a in ax_f.child_axes)


def test_platform_frf():
    """Figure 21: |H| and phase, the resonances, the eigenvalues and the paper's values."""
    frf, eigen = platform(None, 300.0), [300.0, 600.0]
    fig = figures.platform_frf(frf, eigen, PAPER, "Figure 21")
    ax_m, ax_p = fig.axes
    n_paper = sum(len(v) for v in PAPER.values())
    assert len(lines(ax_m)) == 1 + len(frf.resonances) + len(eigen) + n_paper
    np.testing.assert_allclose(lines(ax_m)[0].get_ydata(), np.abs(frf.response), rtol=1e-12)
    np.testing.assert_allclose(lines(ax_p)[0].get_ydata(), phase_deg(frf.response), atol=1e-9)
    assert lines(ax_m)[1].get_xdata()[0] == frf.resonances[0].peak_hz
    assert ax_m.get_ylabel() == "compliance [m/N]" and ax_m.get_yscale() == "log"


def test_platform_spectra():
    """Figures 23, 24: one panel per set, PSD = |H|^2 with its peaks."""
    frfs = [platform(g, fn) for g, fn in zip(SETS, (350.0, 400.0), strict=True)]
    fig = figures.platform_spectra(frfs, "Figure 23")
    assert len(fig.axes) == len(frfs)
    for ax, frf in zip(fig.axes, frfs, strict=True):
        assert len(lines(ax)) == 1 + len(frf.resonances)
        np.testing.assert_allclose(lines(ax)[0].get_ydata(), np.abs(frf.response) ** 2,
                                   rtol=1e-12)
    assert fig.axes[0].get_title() == "Figure 23"
    assert fig.axes[-1].get_xlabel() == "frequency [Hz]"


def test_calibrated_frfs():
    """The calibrated robots' |H| with the target pairs, over 100-1000 Hz."""
    frfs = [("this robot", platform(None, 300.0)), ("calibrated", platform(None, 320.0))]
    fig = figures.calibrated_frfs(frfs, PAPER)
    (ax,) = fig.axes
    assert len(lines(ax)) == len(frfs) + sum(len(v) for v in PAPER.values())
    np.testing.assert_allclose(lines(ax)[1].get_ydata(), np.abs(frfs[1][1].response),
                               rtol=1e-12)
    assert ax.get_xlim() == (100.0, 1000.0)


def test_shaper_sensitivity():
    """Residual vibration [-] against the frequency error [%] of each band, bands shaded."""
    e = np.linspace(-0.3, 0.3, 61)
    curves = [SensitivityCurve("band 1", 50.0, e, 2.0 * np.abs(e), (-0.1, 0.1)),
              SensitivityCurve("band 2", 120.0, e, 4.0 * e**2, (-0.05, 0.2))]
    fig = figures.shaper_sensitivity(curves, "zv shaper")
    (ax,) = fig.axes
    assert len(lines(ax)) == len(curves) + 1 and len(ax.patches) == len(curves)
    np.testing.assert_allclose(lines(ax)[0].get_xdata(), 100.0 * e, rtol=1e-12)
    np.testing.assert_array_equal(lines(ax)[1].get_ydata(), np.maximum(4.0 * e**2, 1e-6))
    assert ax.get_yscale() == "log" and ax.get_title() == "zv shaper"


def test_the_report_writes_a_returned_figure(tmp_path):
    """A returned figure saved as the report does: a PNG of the figure's size at DPI."""
    import matplotlib.image

    frf = platform(None, 300.0)
    fig = figures.platform_frf(frf, [300.0], PAPER, "Figure 21")
    path = save_figure(fig, tmp_path / "fig21.png", dpi=figures.DPI)
    pixels = matplotlib.image.imread(path)
    width, height = fig.get_size_inches() * figures.DPI
    assert pixels.shape[:2] == (round(height), round(width))
    assert pixels[..., :3].std() > 0.05  # not a blank canvas
