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

Beyond the paper, the stage "moves" compares S-curve, input-shaped and planned moves
(:mod:`pinflex.report.motion`, position loop; ``summary["motion"]``, figure
``motion_comparison.png``) on any robot with a default workspace box (not a ``[robot]
urdf`` robot) and ``[drive]`` limits; its size is the resolution's (``full``: every
move with plans, ``reduced``: one move without, ``quick``: left out).

Any robot kind. On a robot that is not the paper's kind (the linear Delta,
:func:`~pinflex.tuning.optimize.is_paper_robot`) the same analysis runs at the
robot's home pose, decided per study (``summary["not_applicable"]`` says why):

- gain sets: the paper's pattern around the robot's own gains
  (:func:`~pinflex.report.studies.scaled_gain_sets`; the paper's gains are in the
  linear Delta's units);
- Figures 14, 17 (no mechanism): only for a robot with a lumped load (the Delta
  kinds), skipped for a ``[robot] urdf`` robot;
- Figures 15-21, 23, 24 and the tuning: as for the paper's robot (steps along z in
  the robot's own proportions, :func:`~pinflex.report.studies.step_weights`), with no
  paper values drawn and no comparison with the paper's best gain set;
- the frequency table: the platform x, y and z resonances (FRF, two-pole fit) with
  the nearest coupled and mechanical eigenfrequencies, no 20-sim/ADAMS columns;
- no calibration (its targets are the paper's pairs) and no trend verdicts (they
  are the paper's claims about its gain sets).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from pinflex.calibration.fit import TUBE_AT_FIXED_MASS, calibrate, platform_z_modes
from pinflex.coupled.linearization import coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.fileio import atomic_write_text, json_text, jsonable
from pinflex.flexible.robot import robot_of
from pinflex.plotting import save_figure
from pinflex.report import figures, motion, studies, trends
from pinflex.report.paper import (
    DEVIATION_20SIM_ADAMS,
    FREQ_20SIM,
    FREQ_ADAMS,
    relative_deviation_pct,
)
from pinflex.report.summary import markdown
from pinflex.robot_file import RobotFile
from pinflex.sweep.workspace_map import kind_box
from pinflex.tuning.optimize import (
    TuningProblem,
    is_paper_robot,
    tune,
    worst_poses,
    write_tuned_robot,
)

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
    "moves: S-curve, input-shaped and planned (beyond the paper)",
    "frequency table, trends and summary",
)
"""The report's stages, in order."""

Progress = Callable[[int, int, str, float], None]
"""progress(stage number from 1, number of stages, stage name, elapsed seconds)."""


@dataclass(frozen=True)
class Resolution:
    """Grids and records of the report (``full`` for the report, ``reduced``, ``quick`` for tests).

    ``quick`` also leaves the tuning out (``tuning = False``) and the move comparison
    (``motion = None``); ``reduced`` compares one move without a plan
    (:data:`pinflex.report.motion.REDUCED`), ``full`` every move with plans.
    """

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
    tuning: bool = True
    motion: motion.ComparisonSize | None = None

    @property
    def platform_freqs_hz(self) -> np.ndarray:
        """Linear grid of the platform FRFs [Hz] (its spacing is the frequency resolution)."""
        n = int(round(self.platform_f_max_hz / self.platform_df_hz))
        return self.platform_df_hz * np.arange(1, n + 1)


RESOLUTIONS = {
    "full": Resolution(np.geomspace(0.01, 1e4, 2401), 0.05, 1500.0, 0.4, 20000.0, 1.5,
                       5000.0, 2.0, 8000.0, (10.0, 1000.0), tuning_worst_poses=2,
                       motion=motion.FULL),
    "reduced": Resolution(np.geomspace(0.01, 1e4, 361), 0.25, 1000.0, 0.1, 10000.0, 1.0,
                          2500.0, 0.5, 4000.0, (10.0, 1000.0), motion=motion.REDUCED),
    "quick": Resolution(np.geomspace(0.1, 1e4, 121), 0.25, 700.0, 0.05, 5000.0, 0.3,
                        2000.0, 0.25, 2000.0, (10.0, 700.0), tuning=False),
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


def _has_workspace_box(params: RobotFile) -> bool:
    """Whether the robot's kind has a default workspace box (to map for worst poses)."""
    try:
        kind_box(params)
    except ConfigError:
        return False
    return True


def _tuning(params: RobotFile, res: Resolution, out: Path, pose: np.ndarray) -> dict:
    """Tune the gains at the home pose (and the map's worst poses) at the default limits.

    The worst poses need a workspace box to map: a robot without one (a ``[robot]
    urdf`` robot) is tuned at its home pose alone.
    """
    poses = [pose]
    if res.tuning_worst_poses and _has_workspace_box(params):
        poses += list(worst_poses(params, res.tuning_worst_poses))
    problem = TuningProblem(params, np.array(poses))
    result = tune(problem)
    write_tuned_robot(params, result.tuned.gains, out / "tuned_gains.toml")
    best = result.paper_best
    limits = problem.limits
    summary = {
        "objective": "-3 dB bandwidth of platform_z for equal position references (coupled "
                     "linear model, mechanism included) at the home pose",
        "limits": {"min_damping": limits.min_damping, "max_peak_ratio": limits.max_peak_ratio,
                   "min_gain_margin_db": limits.min_gain_margin_db,
                   "min_velocity_phase_margin_deg": limits.min_velocity_phase_margin_deg,
                   "min_position_phase_margin_deg": limits.min_position_phase_margin_deg},
        "poses": result.poses, "tuned": _assessment_dict(result.tuned),
        "paper_best": None if best is None else _assessment_dict(best),
        "limiting": result.limiting,
        "bandwidth_ratio": None if best is None else result.tuned.bandwidth_hz / best.bandwidth_hz,
        "robot_file": "tuned_gains.toml",
    }
    if best is None:
        summary["objective"] = ("-3 dB bandwidth of platform_z for the position references "
                                "that move the end effector along z (coupled linear model, "
                                "mechanism included) at the home pose")
        summary["start"] = _assessment_dict(result.start)
        summary["position_unit"] = problem.unit
    return summary


NOT_APPLICABLE = {
    "gain_sets": "the paper's gain sets are in the linear Delta's units; the paper's pattern "
                 "(k_pv, T_iv) x 1, 2, 3 and k_pp x 0.6, 0.8, 1 is applied to this robot's "
                 "own gains",
    "frequency_table_paper_columns": "the 20-sim and ADAMS values are the paper's robot's",
    "calibrations": "the calibration targets are the paper's frequency pairs",
    "trends": "the trends are the paper's claims about its robot and its gain sets",
    "tuning_paper_best": "the paper's gain sets are in the linear Delta's units",
}
"""What the report leaves out on a robot that is not the paper's kind, and why."""

NO_LUMPED_LOAD = ("the servo loops without the mechanism need a lumped load at the motor, "
                  "which a [robot] urdf robot does not have")
"""Why Figures 14 and 17 are skipped on a robot without a lumped load."""


def _nearest(values: np.ndarray, target: float) -> float:
    return float(values[np.argmin(np.abs(values - target))])


def _axis_rows(frf: studies.PlatformFRF, coupled_hz: np.ndarray,
               mechanical_hz: np.ndarray) -> list[dict]:
    """The frequency-table rows of one axis: each resonance and the nearest eigenvalues."""
    return [{"order": k, "model_hz": r.frequency_hz, "damping_ratio": r.damping_ratio,
             "peak_hz": r.peak_hz, "peak_compliance_m_per_n": r.peak_magnitude,
             "coupled_eigen_hz": _nearest(coupled_hz, r.frequency_hz),
             "mechanical_eigen_hz": _nearest(mechanical_hz, r.frequency_hz)}
            for k, r in enumerate(frf.resonances, start=1)]


def run_report(params: RobotFile, out_dir: str | Path, resolution: str = "full",
               progress: Progress | None = None, config_name: str = "reference robot") -> dict:
    """Run every stage on ``params`` (any kind), write the figures and summaries to ``out_dir``.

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

    paper_robot = is_paper_robot(params)
    delta = cast(Any, params)  # the paper's kind, where the paper's stages use it
    rob = robot_of(params)
    pose = np.asarray(rob.home_pose, dtype=float)
    if paper_robot:
        vsets, psets = studies.velocity_gain_sets(), studies.position_gain_sets()
    else:
        vsets, psets = studies.scaled_gain_sets(params)
    not_applicable: dict[str, str] = {} if paper_robot else dict(NOT_APPLICABLE)
    files: list[str] = []

    def fig(name: str, func, *args) -> None:
        save_figure(func(*args), out / name, dpi=figures.DPI)
        files.append(name)

    # ---- Figures 14, 17
    stage()
    vfrf: list[studies.LoopResponse] = []
    pfrf: list[studies.LoopResponse] = []
    if rob.lumped_load_inertia is None:
        not_applicable["servo_frequency_responses"] = NO_LUMPED_LOAD
    else:
        vfrf = studies.servo_frequency_responses(params, "velocity", vsets, res.servo_freqs_hz)
        pfrf = studies.servo_frequency_responses(params, "position", psets, res.servo_freqs_hz)
        fig("fig14_velocity_loop_frf.png", figures.loop_frequency_responses, vfrf,
            "Figure 14: velocity loop closed, no mechanism (speed ref -> motor speed)")
        fig("fig17_position_loop_frf.png", figures.loop_frequency_responses, pfrf,
            "Figure 17: position loop closed, no mechanism (position ref -> "
            f"{rob.actuator_signal})")

    # ---- Figures 15, 16, 18, 19
    stage()
    vstep = studies.coupled_step_responses(params, "velocity", vsets, res.velocity_step_s,
                                           res.velocity_rate_hz, pose)
    pstep = studies.coupled_step_responses(params, "position", psets, res.position_step_s,
                                           res.position_rate_hz, pose)
    vpsd = [studies.step_spectrum(s) for s in vstep]
    ppsd = [studies.step_spectrum(s) for s in pstep]
    fig("fig15_velocity_loop_step.png", figures.step_responses, vstep,
        "Figure 15: velocity-loop step with the mechanism (all three speed refs)",
        f"{vstep[0].output.replace('_', ' ')} / step [-]")
    fig("fig16_velocity_loop_step_psd.png", figures.step_spectra, vpsd,
        "Figure 16: PSD of the velocity-loop step responses (Welch)", "1/Hz")
    fig("fig18_position_loop_step.png", figures.step_responses, pstep,
        "Figure 18: position-loop step with the mechanism (all three position refs)",
        "slider 1 height / step [-]" if paper_robot
        else f"{pstep[0].output.replace('_', ' ')} / step [-]")
    fig("fig19_position_loop_step_psd.png", figures.step_spectra, ppsd,
        "Figure 19: PSD of the position-loop step responses (Welch)", "1/Hz")

    # ---- Figures 20, 21
    stage()
    sweep = studies.swept_sine(params, *res.sweep_hz, res.sweep_s, res.sweep_rate_hz,
                               pose=pose)
    fig("fig20_sweep_signal.png", figures.sweep_signal, sweep)
    cmodes = coupled_modes(CoupledSystem(rob, "position"), pose)
    if paper_robot:
        frf = studies.platform_frf(params, res.platform_freqs_hz)
        eigen = platform_z_modes(delta).frequencies_hz
        paper = {"20-sim": [p.value for p in FREQ_20SIM],
                 "ADAMS": [p.value for p in FREQ_ADAMS]}
        axis_frfs = {"z": frf}
    else:
        axis_frfs = {a: studies.platform_frf(params, res.platform_freqs_hz, pose=pose, axis=a,
                                             minimum=1) for a in studies.AXES}
        frf = axis_frfs["z"]
        mechanical = np.asarray(rob.modes(pose).frequencies_hz, dtype=float)
        eigen = np.array([_nearest(mechanical, r.frequency_hz) for r in frf.resonances])
        paper = {}
    coupled_eigen = [_nearest(cmodes.frequencies_hz, r.frequency_hz) for r in frf.resonances]
    fig("fig21_platform_z_frf.png", figures.platform_frf, frf, eigen, paper,
        "Figure 21: platform z FRF, coupled model (position loop closed)")

    # ---- Figures 23, 24
    stage()
    vspec = studies.platform_spectra(params, vsets, res.platform_freqs_hz, pose)
    pspec = studies.platform_spectra(params, psets, res.platform_freqs_hz, pose)
    fig("fig23_platform_psd_velocity_sets.png", figures.platform_spectra, vspec,
        "Figure 23: PSD of the platform z FRF, velocity-loop sets (unit white force)")
    fig("fig24_platform_psd_position_gains.png", figures.platform_spectra, pspec,
        "Figure 24: PSD of the platform z FRF, position-loop gains (unit white force)")

    # ---- calibrations
    calibrations: dict[str, dict] = {}
    calibrated_frfs: list[tuple[str, studies.PlatformFRF]] = [("this robot", frf)]
    for name, pair in (("20-sim", FREQ_20SIM), ("ADAMS", FREQ_ADAMS)):
        stage()
        if not paper_robot:
            continue
        targets = [p.value for p in pair]
        cal = calibrate(delta, targets, CALIBRATION_FREE)
        robot_file = f"calibrated_{name.lower().replace('-', '')}.toml"
        atomic_write_text(out / robot_file, cal.params.to_toml())
        cfrf = studies.platform_frf(cal.params, res.platform_freqs_hz)
        calibrated_frfs.append((f"calibrated to {name}", cfrf))
        frf_hz = [r.frequency_hz for r in cfrf.resonances]
        calibrations[name] = {
            **cal.to_dict(), "robot_file": robot_file, "frf_hz": frf_hz,
            "frf_vs_target_pct": [100.0 * (f - t) / t
                                  for f, t in zip(frf_hz, targets, strict=True)]}
    if paper_robot:
        fig("calibration_platform_z_frf.png", figures.calibrated_frfs, calibrated_frfs, paper)

    # ---- tuning, beyond the paper: more bandwidth within stated limits
    stage()
    tuning = _tuning(params, res, out, pose) if res.tuning else None

    # ---- moves, beyond the paper: S-curve, input-shaped and planned
    stage()
    moves = None
    if res.motion is None:
        not_applicable["motion"] = f"left out at resolution {resolution!r}"
    elif (reason := motion.not_applicable(params)) is not None:
        not_applicable["motion"] = reason
    else:
        moves = motion.compare_moves(params, "position", res.motion).to_dict()
        fig("motion_comparison.png", figures.move_comparison, moves)

    # ---- table, trends, summary
    stage()
    frf_hz = [r.frequency_hz for r in frf.resonances]
    if paper_robot:
        table: dict[str, list[dict]] = {
            "this robot": _deviation_rows(frf_hz),
            **{f"calibrated to {k}": _deviation_rows(v["frf_hz"])
               for k, v in calibrations.items()}}
        found = [
            trends.velocity_bandwidth(vfrf, vstep),
            trends.velocity_phase_margin(vfrf),
            trends.velocity_fastest_lowest(vstep, vpsd),
            trends.position_bandwidth(pfrf, pstep),
            trends.position_fastest_lowest(pstep, ppsd),
            trends.platform_resonances(frf, eigen, delta,
                                       {k: v["frf_hz"] for k, v in calibrations.items()}),
            trends.velocity_gains_lower_resonances(vspec),
            trends.position_gain_raises_first(pspec),
        ]
    else:
        table = {f"platform_{a}": _axis_rows(f, cmodes.frequencies_hz, mechanical)
                 for a, f in axis_frfs.items()}
        found = []
    summary: dict[str, Any] = {
        "format": FORMAT,
        "robot": config_name,
        "paper_robot": paper_robot,
        "pose": pose,
        "resolution": resolution,
        "figures": files,
        "servo_frequency_responses": {"velocity": [_loop_dict(r) for r in vfrf],
                                      "position": [_loop_dict(r) for r in pfrf]},
        "step_responses": {"velocity": [_step_dict(*sp) for sp in zip(vstep, vpsd, strict=True)],
                           "position": [_step_dict(*sp) for sp in zip(pstep, ppsd, strict=True)],
                           "definition": "references of all three chains step by one unit "
                                         "together; output motor_speed_1 / slider_1"
                           if paper_robot else
                           "references of all chains step together in the proportions "
                           "that move the end effector along z, one unit on the reference "
                           "chain; output that chain's motor speed / actuator position"},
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
        "motion": moves,
    }
    if not res.tuning:
        not_applicable["tuning"] = f"left out at resolution {resolution!r}"
    if not_applicable:
        summary["not_applicable"] = not_applicable
    stage_times[last_name] = time.perf_counter() - last_start
    summary["wall_time_s"] = time.perf_counter() - start
    summary["stage_times_s"] = stage_times
    summary = jsonable(summary)
    atomic_write_text(out / "summary.json", json_text(summary, indent=2) + "\n")
    atomic_write_text(out / "summary.md", markdown(summary))
    return summary


__all__ = ["CALIBRATION_FREE", "FORMAT", "RESOLUTIONS", "STAGES", "Resolution", "run_report"]
