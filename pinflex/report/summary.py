"""summary.md: the report's summary (the content of summary.json) as Markdown tables and text."""

from __future__ import annotations

from typing import Any

from pinflex.report import motion


def _f(value: Any, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _value(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_f(x) for x in value) + "]"
    return _f(value)


def _table(header: list[str], rows: list[list[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_f(v) for v in row) + " |" for row in rows]
    return lines + [""]


def _axis_table(s: dict[str, Any]) -> list[str]:
    """The frequency table of a robot that is not the paper's: platform x, y, z resonances."""
    out = ["## Frequency table (platform x, y and z resonances)", "",
           "Read off the coupled platform FRFs (force along the axis -> motion along it, "
           "position loop closed) with a local two-pole fit, beside the nearest eigenvalues "
           "of the coupled closed loop and of the mechanical subsystem.", ""]
    rows = [[name, r["order"], r["model_hz"], r["damping_ratio"], r["coupled_eigen_hz"],
             r["mechanical_eigen_hz"]]
            for name, table in s["frequency_table"].items() for r in table]
    out += _table(["axis", "order", "FRF [Hz]", "damping ratio", "coupled eigen [Hz]",
                   "mechanical eigen [Hz]"], rows)
    out += ["## Left out on this robot", ""]
    out += [f"- {k.replace('_', ' ')}: {v}." for k, v in s["not_applicable"].items()] + [""]
    return out


def markdown(s: dict[str, Any]) -> str:
    """The summary as Markdown."""
    if not s.get("paper_robot", True):
        return _generic_markdown(s)
    out = [f"# pinflex report: {s['robot']}", "",
           "The analysis of section 4 of Wang et al., Appl. Sci. 2025, 15, 5471, repeated on "
           f"this model (resolution '{s['resolution']}', {s['wall_time_s']:.1f} s). Figures are "
           "in this directory; every number is in summary.json.", ""]
    out += ["## Frequency table (platform z, first and second resonance)", "",
            "Read off the coupled platform-z FRF (position loop closed) with a local two-pole fit;"
            " deviations as the paper computes them, |f - f_ref| / f_ref.", ""]
    rows = []
    for name, table in s["frequency_table"].items():
        for r in table:
            rows.append([name, r["order"], r["model_hz"], r["paper_20sim_hz"],
                         r["paper_adams_hz"], r["model_vs_20sim_pct"], r["model_vs_adams_pct"]])
    out += _table(["model", "order", "model [Hz]", "20-sim [Hz]", "ADAMS [Hz]",
                   "vs 20-sim [%]", "vs ADAMS [%]"], rows)
    ref = s["frequency_table"]["this robot"]
    out += [f"The paper's own deviation 20-sim vs ADAMS: {ref[0]['paper_20sim_vs_adams_pct']:.3f} %"
            f" and {ref[1]['paper_20sim_vs_adams_pct']:.3f} % (printed "
            f"{ref[0]['paper_printed_pct']} % and {ref[1]['paper_printed_pct']} %).", ""]
    pf = s["platform_frf"]
    out += [f"Eigenvalue analysis of the same model: mechanical subsystem "
            f"{', '.join(_f(v, 6) for v in pf['eigen_mechanical_hz'])} Hz, coupled closed loop "
            f"{', '.join(_f(v, 6) for v in pf['eigen_coupled_hz'])} Hz; FRF resolution "
            f"{pf['resolution_hz']} Hz.", ""]
    out += ["## Calibration", "",
            "Free: the rod as a tube of unchanged mass (outer diameter, so EI) and the pulley "
            "transmission l; targets the platform-z resonances (see pinflex.calibration.fit).", ""]
    rows = []
    for name, c in s["calibrations"].items():
        params = ", ".join(f"{k} = {_f(v, 7)}" for k, v in c["parameters"].items())
        rows.append([name, params, ", ".join(_f(v, 6) for v in c["model_hz"]),
                     f"{c['max_relative_residual']:.2e}", c["rank"], c["condition"],
                     ", ".join(f"{v:+.4f}" for v in c["frf_vs_target_pct"]), c["robot_file"]])
    out += _table(["pair", "identified", "model [Hz]", "max rel. residual", "rank",
                   "condition", "FRF vs target [%]", "robot file"], rows)
    out += ["## Trends the paper claims", ""]
    out += _trends(s)
    out += _common(s)
    return "\n".join(out)


def _generic_markdown(s: dict[str, Any]) -> str:
    """The summary of a robot that is not the paper's (no paper columns, calibrations, trends)."""
    out = [f"# pinflex report: {s['robot']}", "",
           "The analysis of section 4 of Wang et al., Appl. Sci. 2025, 15, 5471, on a robot "
           f"that is not the paper's, at its home pose {_value(list(s['pose']))} m (resolution "
           f"'{s['resolution']}', {s['wall_time_s']:.1f} s). Figures are in this directory; "
           "every number is in summary.json.", ""]
    out += _axis_table(s)
    pf = s["platform_frf"]
    out += [f"Eigenvalue analysis near the z resonances: mechanical subsystem "
            f"{', '.join(_f(v, 6) for v in pf['eigen_mechanical_hz'])} Hz, coupled closed loop "
            f"{', '.join(_f(v, 6) for v in pf['eigen_coupled_hz'])} Hz; FRF resolution "
            f"{pf['resolution_hz']} Hz.", ""]
    out += _common(s)
    return "\n".join(out)


def _trends(s: dict[str, Any]) -> list[str]:
    out: list[str] = []
    for t in s["trends"]:
        out += [f"### {t['figure']}: {t['verdict']}", "", f"*Paper:* {t['claim']}.", "",
                f"*This model:* {t['reason']}", "",
                "*Evidence:* " + "; ".join(f"{k} = {_value(v)}" for k, v in t["evidence"].items()
                                          if not isinstance(v, dict)),
                "", "Figures: " + ", ".join(f"`{f}`" for f in t["figures"]), ""]
    return out


def _common(s: dict[str, Any]) -> list[str]:
    """Servo loops, steps, platform PSDs, tuning and the figures: every robot."""
    out = ["## Servo loops and steps", ""]
    rows = [[loop, r["set"], r["bandwidth_hz"], r["phase_margin_deg"], r["gain_crossover_hz"],
             r["peak_db"]] for loop, rs in s["servo_frequency_responses"].items() for r in rs]
    out += _table(["loop", "set", "bandwidth [Hz]", "phase margin [deg]", "crossover [Hz]",
                   "peak [dB]"], rows)
    rows = [[loop, r["set"], r["rise_time_s"], r["settling_time_s"], r["overshoot_pct"],
             r["psd_peak_hz"], r["psd_peak"]] for loop, rs in s["step_responses"].items()
            if isinstance(rs, list) for r in rs]
    out += _table(["loop", "set", "rise [s]", "settling 2 % [s]", "overshoot [%]",
                   "PSD peak [Hz]", "PSD peak [1/Hz]"], rows)
    rows = [[kind, e["set"], r["frequency_hz"], r["damping_ratio"], r["peak_psd_m2_per_hz"]]
            for kind in ("velocity_sets", "position_gains")
            for e in s["platform_psd"][kind] for r in e["resonances"]]
    out += ["## Platform PSD peaks (Figures 23, 24)", ""]
    out += _table(["sets", "set", "resonance [Hz]", "damping ratio", "PSD peak [m^2/Hz]"], rows)
    tu = s.get("tuning")
    if tu:
        out += ["## Controller tuning (beyond the paper)", "",
                f"Objective: {tu['objective']}; limits "
                + ", ".join(f"{k} = {_value(v)}" for k, v in tu["limits"].items())
                + f"; checked at {len(tu['poses'])} pose(s). Limiting: {tu['limiting']}.", ""]
        other = (("paper's best", tu["paper_best"]) if tu["paper_best"] is not None
                 else ("robot file's", tu["start"]))
        rows = [[name, a["gains"]["kpp"], a["gains"]["kpv"], a["gains"]["tiv"],
                 a["bandwidth_hz"], "yes" if a["feasible"] else "no"]
                for name, a in (("tuned", tu["tuned"]), other)]
        out += _table(["gains", "k_pp", "k_pv", "T_iv [s]", "bandwidth [Hz]", "meets limits"],
                      rows)
        if tu["paper_best"] is not None:
            out += [f"The tuned gains give {tu['bandwidth_ratio']:.3g}x the paper's best set's "
                    f"bandwidth (robot file `{tu['robot_file']}`). The linear model knows no "
                    "voltage limit: large steps saturate the drive.", ""]
        else:
            out += [f"Robot file with the tuned gains: `{tu['robot_file']}` (positions in "
                    f"{tu['position_unit']}). The linear model knows no voltage limit: large "
                    "steps saturate the drive.", ""]
    out += _motion(s)
    out += ["## Figures", ""] + [f"![{f}]({f})" for f in s["figures"]] + [""]
    return out


def _motion(s: dict[str, Any]) -> list[str]:
    """The move comparison (beyond the paper), when it ran."""
    entry = s.get("motion")
    if not entry:
        return []
    lim = entry["limits"]
    out = ["## Moves: S-curve, input-shaped and planned (beyond the paper)", "",
           f"Measured on the nonlinear simulation ({entry['loop']} loop). Move time T: the "
           f"fastest S-curve within {entry['move_fraction']:g} of the drive's limits "
           f"({lim['voltage_v']:g} V, {lim['current_a']:g} A, {lim['motor_speed_rad_s']:g} "
           "rad/s) plus the shaper's delay; the shaped move is that S-curve convolved with "
           "the shaper, so both arrive at T. Equal-residual S-curves are searched from the "
           f"fastest within {entry['drive_fraction']:g} of the limits; plans bound the "
           f"residual to {lim['plan_residual_m']:g} m. Times in ms, residuals in um.", ""]
    header, rows = motion.table(entry)
    return out + _table(header, rows)


__all__ = ["markdown"]
