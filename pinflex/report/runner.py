"""``pinflex report``: the paper's section-4 analysis in stages, figures and a summary.

:func:`run_report` runs the stages of :data:`STAGES` on one robot, writes the
PNG figures, ``summary.json`` (every number behind the figures, the frequency
table, the calibrations, the trend verdicts) and ``summary.md`` into a
directory, and calls ``progress(index, total, stage, elapsed_s)`` before each
stage (the command line prints it on standard error).

The gain sets are the paper's (:data:`~pinflex.report.paper.VELOCITY_SETS`,
:data:`~pinflex.report.paper.POSITION_GAINS`) over the robot's other values; the
platform FRF of Figure 21 and the calibrations use the robot's own gains. The
calibrations free :data:`CALIBRATION_FREE` and write ``calibrated_20sim.toml``
and ``calibrated_adams.toml``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pinflex.calibration.fit import TUBE_AT_FIXED_MASS, calibrate, platform_z_modes
from pinflex.coupled.linearization import coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.fileio import atomic_write_text, json_text, jsonable
from pinflex.params import DeltaParameters
from pinflex.plotting import save_figure
from pinflex.report import figures, studies, trends
from pinflex.report.paper import (
    DEVIATION_20SIM_ADAMS,
    FREQ_20SIM,
    FREQ_ADAMS,
    relative_deviation_pct,
)
from pinflex.report.summary import markdown
from pinflex.tuning.optimize import TuningProblem, tune, worst_poses, write_tuned_robot

log = logging.getLogger(__name__)

FORMAT = "pinflex-report-1"
"""Value of ``format`` in summary.json."""

CALIBRATION_FREE = (TUBE_AT_FIXED_MASS, "drive.transmission")
"""Free parameters of the report's calibrations: rod EI (tube at fixed mass) and pulley l."""

STAGES = (
    "servo loops without the mechanism (Figures 14, 17)",
    "step responses with the mechanism and their PSDs (Figures 15, 16, 18, 19)",
    "swept sine and platform z FRF (Figures 20, 21)",
    "platform PSDs for the gain sets (Figures 23, 24)",
    "calibration to the 20-sim pair",
    "calibration to the ADAMS pair",
    "controller tuning against the coupled vibration (beyond the paper)",
    "frequency table, trends and summary",
)
"""The report's stages, in order."""

Progress = Callable[[int, int, str, float], None]
"""progress(stage number from 1, number of stages, stage name, elapsed seconds)."""


@dataclass(frozen=True)
class Resolution:
    """Grids and records of the report (``full`` for the report, ``reduced`` for tests)."""

    servo_freqs_hz: np.ndarray
    platform_df_hz: float
    platform_f_max_hz: float
    velocity_step_s: float
    velocity_rate_hz: float
    position_step_s: float
    position_rate_hz: float
    sweep_s: float
    sweep_rate_hz: float
    sweep_hz: tuple[float, float]
    tuning_worst_poses: int = 0

    @property
    def platform_freqs_hz(self) -> np.ndarray:
        """Linear grid of the platform FRFs [Hz] (its spacing is the frequency resolution)."""
        n = int(round(self.platform_f_max_hz / self.platform_df_hz))
        return self.platform_df_hz * np.arange(1, n + 1)


RESOLUTIONS = {
    "full": Resolution(np.geomspace(0.01, 1e4, 2401), 0.05, 1500.0, 0.4, 20000.0, 1.5,
                       5000.0, 2.0, 8000.0, (10.0, 1000.0), tuning_worst_poses=2),
    "reduced": Resolution(np.geomspace(0.01, 1e4, 361), 0.25, 1000.0, 0.1, 10000.0, 1.0,
                          2500.0, 0.5, 4000.0, (10.0, 1000.0)),
}
"""The named resolutions."""


def _loop_dict(r: studies.LoopResponse) -> dict:
    return {"set": r.gains.label, "gains": r.gains.values, "bandwidth_hz": r.bandwidth_hz,
            "peak_db": r.peak_db, "phase_margin_deg": r.margins.phase_margin_deg,
            "gain_margin_db": r.margins.gain_margin_db,
            "gain_crossover_hz": r.margins.gain_crossover_hz}


def _step_dict(s: studies.StepResult, sp: studies.Spectrum) -> dict:
    return {"set": s.gains.label, "gains": s.gains.values, "output": s.output,
            "rise_time_s": s.rise_time_s, "settling_time_s": s.settling_time_s,
            "overshoot_pct": s.overshoot_pct, "peak": float(np.max(s.response)),
            "psd_peak_hz": sp.peak_hz, "psd_peak": sp.peak_density,
            "psd_resolution_hz": float(sp.freqs_hz[1] - sp.freqs_hz[0])}


def _resonances(frf: studies.PlatformFRF) -> list[dict]:
    return [{"frequency_hz": r.frequency_hz, "damping_ratio": r.damping_ratio,
             "peak_hz": r.peak_hz, "peak_compliance_m_per_n": r.peak_magnitude,
             "peak_psd_m2_per_hz": r.peak_magnitude**2, "prominence_db": r.prominence_db}
            for r in frf.resonances]


def _deviation_rows(frf_hz: list[float]) -> list[dict]:
    rows = []
    for k, (f, p20, pad, dev) in enumerate(zip(frf_hz, FREQ_20SIM, FREQ_ADAMS,
                                               DEVIATION_20SIM_ADAMS, strict=True), start=1):
        rows.append({
            "order": k, "model_hz": f, "paper_20sim_hz": p20.value, "paper_adams_hz": pad.value,
            "model_vs_20sim_pct": relative_deviation_pct(f, p20.value),
            "model_vs_adams_pct": relative_deviation_pct(f, pad.value),
            "paper_20sim_vs_adams_pct": relative_deviation_pct(p20.value, pad.value),
            "paper_printed_pct": dev.value})
    return rows


def _assessment_dict(a) -> dict:
    return {"gains": a.gains, "bandwidth_hz": a.bandwidth_hz, "feasible": a.feasible,
            "checks": [{"name": c.name, "value": c.value, "limit": c.limit,
                        "satisfied": c.satisfied, "pose": c.pose} for c in a.checks]}


def _tuning(params: DeltaParameters, res: Resolution, out: Path) -> dict:
    """Tune the gains at the home pose (and the map's worst poses) at the default limits."""
    poses = [np.zeros(3)]
    if res.tuning_worst_poses:
        poses += list(worst_poses(params, res.tuning_worst_poses))
    problem = TuningProblem(params, np.array(poses))
    result = tune(problem)
    write_tuned_robot(params, result.tuned.gains, out / "tuned_gains.toml")
    best = result.paper_best
    limits = problem.limits
    return {
        "objective": "-3 dB bandwidth of platform_z for equal position references (coupled "
                     "linear model, mechanism included) at the home pose",
        "limits": {"min_damping": limits.min_damping, "max_peak_ratio": limits.max_peak_ratio,
                   "min_gain_margin_db": limits.min_gain_margin_db,
                   "min_velocity_phase_margin_deg": limits.min_velocity_phase_margin_deg,
                   "min_position_phase_margin_deg": limits.min_position_phase_margin_deg},
        "poses": result.poses, "tuned": _assessment_dict(result.tuned),
        "paper_best": _assessment_dict(best), "limiting": result.limiting,
        "bandwidth_ratio": result.tuned.bandwidth_hz / best.bandwidth_hz,
        "robot_file": "tuned_gains.toml",
    }


def run_report(params: DeltaParameters, out_dir: str | Path, resolution: str = "full",
               progress: Progress | None = None, config_name: str = "reference robot") -> dict:
    """Run every stage on ``params``, write the figures and summaries to ``out_dir``.

    Returns the summary (the content of summary.json).
    """
    if resolution not in RESOLUTIONS:
        raise ConfigError(f"resolution = {resolution!r}: must be one of "
                          f"{', '.join(RESOLUTIONS)}", key="resolution")
    res = RESOLUTIONS[resolution]
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    start = time.perf_counter()
    stage_times: dict[str, float] = {}
    stage_iter = iter(enumerate(STAGES, start=1))
    last_start, last_name = start, ""

    def stage() -> None:
        nonlocal last_start, last_name
        now = time.perf_counter()
        if last_name:
            stage_times[last_name] = now - last_start
        k, name = next(stage_iter)
        last_start, last_name = now, name
        log.info("stage %d/%d: %s", k, len(STAGES), name)
        if progress is not None:
            progress(k, len(STAGES), name, now - start)

    vsets, psets = studies.velocity_gain_sets(), studies.position_gain_sets()
    files: list[str] = []

    def fig(name: str, func, *args) -> None:
        save_figure(func(*args), out / name, dpi=figures.DPI)
        files.append(name)

    # ---- Figures 14, 17
    stage()
    vfrf = studies.servo_frequency_responses(params, "velocity", vsets, res.servo_freqs_hz)
    pfrf = studies.servo_frequency_responses(params, "position", psets, res.servo_freqs_hz)
    fig("fig14_velocity_loop_frf.png", figures.loop_frequency_responses, vfrf,
        "Figure 14: velocity loop closed, no mechanism (speed ref -> motor speed)")
    fig("fig17_position_loop_frf.png", figures.loop_frequency_responses, pfrf,
        "Figure 17: position loop closed, no mechanism (position ref -> slider)")

    # ---- Figures 15, 16, 18, 19
    stage()
    vstep = studies.coupled_step_responses(params, "velocity", vsets, res.velocity_step_s,
                                           res.velocity_rate_hz)
    pstep = studies.coupled_step_responses(params, "position", psets, res.position_step_s,
                                           res.position_rate_hz)
    vpsd = [studies.step_spectrum(s) for s in vstep]
    ppsd = [studies.step_spectrum(s) for s in pstep]
    fig("fig15_velocity_loop_step.png", figures.step_responses, vstep,
        "Figure 15: velocity-loop step with the mechanism (all three speed refs)",
        "motor 1 speed / step [-]")
    fig("fig16_velocity_loop_step_psd.png", figures.step_spectra, vpsd,
        "Figure 16: PSD of the velocity-loop step responses (Welch)", "1/Hz")
    fig("fig18_position_loop_step.png", figures.step_responses, pstep,
        "Figure 18: position-loop step with the mechanism (all three position refs)",
        "slider 1 height / step [-]")
    fig("fig19_position_loop_step_psd.png", figures.step_spectra, ppsd,
        "Figure 19: PSD of the position-loop step responses (Welch)", "1/Hz")

    # ---- Figures 20, 21
    stage()
    sweep = studies.swept_sine(params, *res.sweep_hz, res.sweep_s, res.sweep_rate_hz)
    fig("fig20_sweep_signal.png", figures.sweep_signal, sweep)
    frf = studies.platform_frf(params, res.platform_freqs_hz)
    eigen = platform_z_modes(params).frequencies_hz
    cmodes = coupled_modes(CoupledSystem(params, "position"), np.zeros(3))
    coupled_eigen = [float(cmodes.frequencies_hz[np.argmin(np.abs(cmodes.frequencies_hz
                                                                   - r.frequency_hz))])
                     for r in frf.resonances]
    paper = {"20-sim": [p.value for p in FREQ_20SIM], "ADAMS": [p.value for p in FREQ_ADAMS]}
    fig("fig21_platform_z_frf.png", figures.platform_frf, frf, eigen, paper,
        "Figure 21: platform z FRF, coupled model (position loop closed)")

    # ---- Figures 23, 24
    stage()
    vspec = studies.platform_spectra(params, vsets, res.platform_freqs_hz)
    pspec = studies.platform_spectra(params, psets, res.platform_freqs_hz)
    fig("fig23_platform_psd_velocity_sets.png", figures.platform_spectra, vspec,
        "Figure 23: PSD of the platform z FRF, velocity-loop sets (unit white force)")
    fig("fig24_platform_psd_position_gains.png", figures.platform_spectra, pspec,
        "Figure 24: PSD of the platform z FRF, position-loop gains (unit white force)")

    # ---- calibrations
    calibrations: dict[str, dict] = {}
    calibrated_frfs: list[tuple[str, studies.PlatformFRF]] = [("this robot", frf)]
    for name, pair in (("20-sim", FREQ_20SIM), ("ADAMS", FREQ_ADAMS)):
        stage()
        targets = [p.value for p in pair]
        cal = calibrate(params, targets, CALIBRATION_FREE)
        robot_file = f"calibrated_{name.lower().replace('-', '')}.toml"
        atomic_write_text(out / robot_file, cal.params.to_toml())
        cfrf = studies.platform_frf(cal.params, res.platform_freqs_hz)
        calibrated_frfs.append((f"calibrated to {name}", cfrf))
        frf_hz = [r.frequency_hz for r in cfrf.resonances]
        calibrations[name] = {
            **cal.to_dict(), "robot_file": robot_file, "frf_hz": frf_hz,
            "frf_vs_target_pct": [100.0 * (f - t) / t
                                  for f, t in zip(frf_hz, targets, strict=True)]}
    fig("calibration_platform_z_frf.png", figures.calibrated_frfs, calibrated_frfs, paper)

    # ---- tuning, beyond the paper: more bandwidth within stated limits
    stage()
    tuning = _tuning(params, res, out)

    # ---- table, trends, summary
    stage()
    frf_hz = [r.frequency_hz for r in frf.resonances]
    table = {"this robot": _deviation_rows(frf_hz),
             **{f"calibrated to {k}": _deviation_rows(v["frf_hz"])
                for k, v in calibrations.items()}}
    found = [
        trends.velocity_bandwidth(vfrf, vstep),
        trends.velocity_phase_margin(vfrf),
        trends.velocity_fastest_lowest(vstep, vpsd),
        trends.position_bandwidth(pfrf, pstep),
        trends.position_fastest_lowest(pstep, ppsd),
        trends.platform_resonances(frf, eigen, params,
                                   {k: v["frf_hz"] for k, v in calibrations.items()}),
        trends.velocity_gains_lower_resonances(vspec),
        trends.position_gain_raises_first(pspec),
    ]
    summary: dict[str, Any] = {
        "format": FORMAT,
        "robot": config_name,
        "resolution": resolution,
        "figures": files,
        "servo_frequency_responses": {"velocity": [_loop_dict(r) for r in vfrf],
                                      "position": [_loop_dict(r) for r in pfrf]},
        "step_responses": {"velocity": [_step_dict(*sp) for sp in zip(vstep, vpsd, strict=True)],
                           "position": [_step_dict(*sp) for sp in zip(pstep, ppsd, strict=True)],
                           "definition": "references of all three chains step by one unit "
                                         "together; output motor_speed_1 / slider_1"},
        "sweep": {"f0_hz": sweep.f0_hz, "f1_hz": sweep.f1_hz, "amplitude_n": sweep.amplitude,
                  "duration_s": float(sweep.t[-1]),
                  "max_platform_z_m": float(np.max(np.abs(sweep.response)))},
        "platform_frf": {"loop": frf.loop, "resolution_hz": res.platform_df_hz,
                         "resonances": _resonances(frf), "eigen_mechanical_hz": eigen,
                         "eigen_coupled_hz": coupled_eigen},
        "platform_psd": {
            "definition": "PSD of platform z under a unit white-noise force on the platform "
                          "in z: |H_zz|^2 x 1 N^2/Hz [m^2/Hz], full cascade",
            "velocity_sets": [{"set": f.gains.label if f.gains is not None else "",
                               "resonances": _resonances(f)} for f in vspec],
            "position_gains": [{"set": f.gains.label if f.gains is not None else "",
                                "resonances": _resonances(f)} for f in pspec]},
        "frequency_table": table,
        "calibrations": calibrations,
        "trends": [t.to_dict() for t in found],
        "tuning": tuning,
    }
    stage_times[last_name] = time.perf_counter() - last_start
    summary["wall_time_s"] = time.perf_counter() - start
    summary["stage_times_s"] = stage_times
    summary = jsonable(summary)
    atomic_write_text(out / "summary.json", json_text(summary, indent=2) + "\n")
    atomic_write_text(out / "summary.md", markdown(summary))
    return summary


__all__ = ["CALIBRATION_FREE", "FORMAT", "RESOLUTIONS", "STAGES", "Resolution", "run_report"]
