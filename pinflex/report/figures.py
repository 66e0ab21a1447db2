"""The report's figures: one function per figure, data in, matplotlib ``Figure`` out.

Every figure has a title, axis labels with units and a legend; frequency axes
are logarithmic, as are magnitudes and spectral densities (the field's habit).
Each function builds its figure on its own Agg canvas (laid out, ready to show in a
notebook or to save) and changes no global state of matplotlib; the report writes
it with :func:`pinflex.plotting.save_figure` at :data:`DPI` (atomic).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from pinflex.linear.bode import unwrapped_phase_deg
from pinflex.motion.shaping import SensitivityCurve
from pinflex.plotting import new_figure
from pinflex.report.studies import LoopResponse, PlatformFRF, Spectrum, StepResult, Sweep

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DPI = 110
"""Resolution of the PNG files [dots per inch]."""


WIDTH_IN = 7.5
"""Width of every figure [inches]."""


def _figure(rows: int = 1, height: float = 4.2, sharex: bool = True):
    """A figure of ``rows`` stacked axes, ``height`` [inches] high."""
    fig = new_figure(WIDTH_IN, height)
    axes = fig.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def _done(fig: Figure) -> Figure:
    """The finished figure, laid out (labels inside the canvas)."""
    fig.tight_layout()
    return fig


def _label_bode(ax_m, ax_p, title: str, magnitude: str) -> None:
    """Axis labels, title and grids of a magnitude-over-phase pair."""
    ax_m.set_ylabel(magnitude)
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.set_title(title)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))


def loop_frequency_responses(responses: Sequence[LoopResponse], title: str) -> Figure:
    """Figures 14 and 17: closed-loop Bode diagrams without the mechanism, one curve per set."""
    fig, (ax_m, ax_p) = _figure(2, 6.0)
    for r in responses:
        label = f"{r.gains.label}: bandwidth {r.bandwidth_hz:.3g} Hz"
        line, = ax_m.semilogx(r.freqs_hz, _db(r.response), label=label)
        ax_p.semilogx(r.freqs_hz, unwrapped_phase_deg(r.freqs_hz, r.response),
                      color=line.get_color(),
                      label=f"{r.gains.label}: phase margin {r.margins.phase_margin_deg:.3g} deg")
        ax_m.axvline(r.bandwidth_hz, color=line.get_color(), ls=":", lw=0.8)
    ax_m.axhline(-3.0103, color="0.5", ls="--", lw=0.8)
    _label_bode(ax_m, ax_p, title, "magnitude [dB]")
    for ax in (ax_m, ax_p):
        ax.legend(fontsize=8)
    return _done(fig)


def step_responses(steps: Sequence[StepResult], title: str, ylabel: str) -> Figure:
    """Figures 15 and 18: unit step responses with the coupled mechanism."""
    fig, (ax,) = _figure(1, 4.2)
    for s in steps:
        ax.plot(1e3 * s.t, s.response,
                label=f"{s.gains.label}: rise {1e3 * s.rise_time_s:.3g} ms, "
                      f"overshoot {s.overshoot_pct:.3g} %")
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8)
    settled = [s.settling_time_s for s in steps if np.isfinite(s.settling_time_s)]
    if settled:
        ax.set_xlim(0.0, 1e3 * min(float(steps[0].t[-1]), 1.5 * max(settled)))
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _done(fig)


def step_spectra(spectra: Sequence[Spectrum], title: str, unit: str) -> Figure:
    """Figures 16 and 19: Welch PSDs of the (dimensionless) step responses, peaks marked."""
    fig, (ax,) = _figure(1, 4.2)
    for s in spectra:
        keep = s.freqs_hz > 0
        line, = ax.loglog(s.freqs_hz[keep], s.density[keep], label=s.label)
        ax.plot([s.peak_hz], [s.peak_density], "o", color=line.get_color(),
                label=f"resonance {s.peak_hz:.4g} Hz: {s.peak_density:.3g}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"PSD [{unit}]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _done(fig)


def sweep_signal(sweep: Sweep) -> Figure:
    """Figure 20: the swept-sine force on the platform and the platform's z response."""
    fig, (ax_f, ax_z) = _figure(2, 5.5)
    ax_f.plot(sweep.t, sweep.force, lw=0.4, label=f"force, {sweep.amplitude:g} N, "
                                                  f"{sweep.f0_hz:g} -> {sweep.f1_hz:g} Hz")
    ax_z.plot(sweep.t, 1e6 * sweep.response, lw=0.4, color="C1", label="platform z")
    ax_f.set_ylabel("force [N]")
    ax_z.set_ylabel("displacement [um]")
    ax_z.set_xlabel("time [s]")
    ax_f.set_title("Figure 20: linear swept sine on the platform in z")
    top = ax_f.secondary_xaxis(
        "top", functions=(lambda t: sweep.f0_hz + (sweep.f1_hz - sweep.f0_hz) * t / sweep.t[-1],
                          lambda f: (f - sweep.f0_hz) * sweep.t[-1] / (sweep.f1_hz - sweep.f0_hz)))
    top.set_xlabel("instantaneous frequency [Hz]")
    for ax in (ax_f, ax_z):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    return _done(fig)


def platform_frf(frf: PlatformFRF, eigen_hz: Sequence[float],
                 paper: dict[str, Sequence[float]], title: str) -> Figure:
    """Figure 21: the platform's z FRF with its resonances, eigenvalues and the paper's values."""
    fig, (ax_m, ax_p) = _figure(2, 6.0)
    keep = frf.freqs_hz > 0
    f, h = frf.freqs_hz[keep], frf.response[keep]
    ax_m.loglog(f, np.abs(h), lw=0.9, label="|H| platform force z -> platform z")
    ax_p.semilogx(f, unwrapped_phase_deg(f, h), lw=0.9, label="phase")
    for k, r in enumerate(frf.resonances, start=1):
        ax_m.plot([r.peak_hz], [r.peak_magnitude], "v", color="C3",
                  label=f"resonance {k}: {r.frequency_hz:.2f} Hz (zeta {r.damping_ratio:.2g})")
    for k, fe in enumerate(eigen_hz):
        ax_m.axvline(fe, color="C2", ls=":", lw=0.9,
                     label="eigenvalue analysis" if k == 0 else None)
    styles = iter(("--", "-."))
    for name, values in paper.items():
        ls = next(styles, ":")
        for k, fv in enumerate(values):
            ax_m.axvline(fv, color="0.4", ls=ls, lw=0.8,
                         label=f"paper, {name}: {', '.join(f'{v:g}' for v in values)} Hz"
                         if k == 0 else None)
    _label_bode(ax_m, ax_p, title, "compliance [m/N]")
    ax_m.legend(fontsize=7)
    return _done(fig)


def platform_spectra(frfs: Sequence[PlatformFRF], title: str) -> Figure:
    """Figures 23 and 24: PSD of the platform's z under unit white-noise force, one panel a set."""
    fig, axes = _figure(len(frfs), 2.4 * len(frfs) + 0.8)
    for ax, frf, tag in zip(axes, frfs, "abcdefgh", strict=False):
        keep = frf.freqs_hz > 0
        ax.loglog(frf.freqs_hz[keep], frf.density[keep], lw=0.9,
                  label=f"({tag}) {frf.gains.label if frf.gains else ''}")
        for k, r in enumerate(frf.resonances, start=1):
            ax.plot([r.peak_hz], [r.peak_magnitude**2], "v", color="C3",
                    label=f"peak {k}: {r.frequency_hz:.2f} Hz, {r.peak_magnitude**2:.3g} m^2/Hz")
        ax.set_ylabel("PSD [m^2/Hz]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    axes[0].set_title(title)
    axes[-1].set_xlabel("frequency [Hz]")
    return _done(fig)


def calibrated_frfs(frfs: Sequence[tuple[str, PlatformFRF]],
                    targets: dict[str, Sequence[float]]) -> Figure:
    """The platform z FRF of the reference and the calibrated robots, with the target pairs."""
    fig, (ax,) = _figure(1, 4.5)
    for label, frf in frfs:
        keep = frf.freqs_hz > 0
        ax.loglog(frf.freqs_hz[keep], np.abs(frf.response[keep]), lw=0.9,
                  label=f"{label}: {', '.join(f'{r.frequency_hz:.2f}' for r in frf.resonances)} Hz")
    styles = iter(("--", "-."))
    for name, values in targets.items():
        ls = next(styles, ":")
        for k, fv in enumerate(values):
            ax.axvline(fv, color="0.4", ls=ls, lw=0.8,
                       label=f"target {name}" if k == 0 else None)
    ax.set_xlim(100.0, 1000.0)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("compliance [m/N]")
    ax.set_title("Calibrated robots: platform z FRF against the paper's frequency pairs")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _done(fig)


def shaper_sensitivity(curves: Sequence[SensitivityCurve], title: str) -> Figure:
    """Residual vibration of a shaper against the frequency error of each shaped mode."""
    fig, (ax,) = _figure(1, 4.2)
    for c in curves:
        line, = ax.semilogy(100.0 * c.error, np.maximum(c.residual, 1e-6), label=c.label)
        ax.axvspan(100.0 * c.band[0], 100.0 * c.band[1], color=line.get_color(), alpha=0.12)
    ax.axhline(1.0, color="0.5", ls="--", lw=0.8, label="unshaped")
    ax.set_xlabel("frequency error of the mode [%]")
    ax.set_ylabel("residual vibration / unshaped [-]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _done(fig)


def _bar(ax, x: float, value: float, ceiling: float, width: float, label: str,
         color: str, hatch: str | None = None) -> None:
    """One bar; a NaN value (nothing found up to ``ceiling``) is drawn hatched at the ceiling."""
    found = bool(np.isfinite(value))
    ax.bar(x, value if found else ceiling, width, label=label, color=color,
           hatch=hatch if found else "//", edgecolor="0.2" if not found else None, lw=0.5)
    if not found:
        ax.annotate(">", (x, ceiling), ha="center", va="bottom", fontsize=8)


def move_comparison(entry: dict) -> Figure:
    """Move time at equal residual and residual at equal time of each compared move.

    ``entry`` is :meth:`pinflex.report.motion.MotionComparison.to_dict`: the upper
    axes give, per move, the shaped move's time ``T`` and the shortest S-curve with its
    residual, and (when planned) the planned move's time and the shortest S-curve with
    its residual (hatched at the search's ceiling when no S-curve up to it has that
    residual); the lower axes the residual vibration of the S-curve and of the shaped
    move at equal time ``T`` (log scale).
    """
    moves = entry["moves"]
    fig, (ax_t, ax_r) = _figure(2, 6.4, sharex=True)
    x = np.arange(len(moves))
    planned = any(m["planned"] is not None for m in moves)
    n = 4 if planned else 2
    w = 0.8 / n
    for i, m in enumerate(moves):
        first = i == 0
        ceiling = m["searched_up_to_s"] * 1e3
        _bar(ax_t, x[i] - 0.4 + 0.5 * w, 1e3 * m["shaped"]["duration_s"], ceiling, w,
             "shaped" if first else "_", "C1")
        _bar(ax_t, x[i] - 0.4 + 1.5 * w, 1e3 * m["scurve_at_shaped_residual"]["duration_s"],
             ceiling, w, "S-curve, shaped's residual" if first else "_", "C0")
        p = m["planned"]
        if p is not None:
            _bar(ax_t, x[i] - 0.4 + 2.5 * w, 1e3 * p["duration_s"], ceiling, w,
                 "planned" if first else "_", "C2")
            _bar(ax_t, x[i] - 0.4 + 3.5 * w, 1e3 * p["scurve_at_planned_residual"]["duration_s"],
                 1e3 * p["searched_up_to_s"], w, "S-curve, planned's residual" if first else "_",
                 "C0", hatch="..")
        ax_r.bar(x[i] - 0.2, 1e6 * m["scurve"]["residual_m"], 0.4,
                 label="S-curve" if first else "_", color="C0")
        ax_r.bar(x[i] + 0.2, 1e6 * m["shaped"]["residual_m"], 0.4,
                 label="shaped" if first else "_", color="C1")
    ax_t.set_ylabel("move time [ms]")
    ax_t.set_title("Move time at equal residual vibration (nonlinear simulation)")
    ax_r.set_yscale("log")
    values = [1e6 * m[k]["residual_m"] for m in moves for k in ("scurve", "shaped")]
    values = [v for v in values if np.isfinite(v) and v > 0.0]
    if values:  # whole decades, at least two: a bar's height reads against its decade
        lo, hi = np.floor(np.log10(min(values))), np.ceil(np.log10(max(values)))
        ax_r.set_ylim(10.0 ** min(lo, hi - 2.0), 10.0 ** hi)
    ax_r.set_ylabel("residual vibration [um]")
    ax_r.set_title("Residual vibration at equal move time T")
    ax_r.set_xticks(x, [m["name"] for m in moves])
    for ax in (ax_t, ax_r):
        ax.grid(True, which="both", axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    return _done(fig)


__all__ = [
    "calibrated_frfs",
    "move_comparison",
    "loop_frequency_responses",
    "platform_frf",
    "platform_spectra",
    "shaper_sensitivity",
    "step_responses",
    "step_spectra",
    "sweep_signal",
]
