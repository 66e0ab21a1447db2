"""``pinflex report`` end to end (reduced resolution), its figures, summary and FRF reading."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from pinflex.cli.main import main
from pinflex.linear.model import LinearModel
from pinflex.report.paper import relative_deviation_pct
from pinflex.report.runner import STAGES
from pinflex.report.studies import read_resonances, step_metrics
from pinflex.report.trends import AGREES, DISAGREES, PARTLY

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

EXPECTED_FIGURES = {
    "motion_comparison.png",
    "fig14_velocity_loop_frf.png", "fig15_velocity_loop_step.png",
    "fig16_velocity_loop_step_psd.png", "fig17_position_loop_frf.png",
    "fig18_position_loop_step.png", "fig19_position_loop_step_psd.png",
    "fig20_sweep_signal.png", "fig21_platform_z_frf.png",
    "fig23_platform_psd_velocity_sets.png", "fig24_platform_psd_position_gains.png",
    "calibration_platform_z_frf.png",
}

CALIBRATION_TOLERANCE_PCT = 0.1
"""The calibrated models must meet the paper's pairs to this [%] on the FRF."""


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """Run ``pinflex report`` once at reduced resolution: (status, directory, stderr)."""
    out = tmp_path_factory.mktemp("report")
    capture = pytest.MonkeyPatch()
    import io
    import sys

    err = io.StringIO()
    capture.setattr(sys, "stderr", err)
    try:
        status = main(["report", "--out", str(out), "--resolution", "reduced"])
    finally:
        capture.undo()
    return status, out, err.getvalue()


def test_report_runs_with_a_progress_line_per_stage(report):
    """Report runs with a progress line per stage."""
    status, out, err = report
    assert status == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("pinflex report [")]
    assert len(lines) == len(STAGES) + 1  # one as each stage starts, one at the end
    assert f" 0/{len(STAGES)} stages " in lines[0] and STAGES[0] in lines[0]
    assert f" {len(STAGES)}/{len(STAGES)} stages 100%" in lines[-1]
    assert (out / "summary.json").is_file() and (out / "summary.md").is_file()


def test_every_figure_is_a_png_with_content(report):
    """Every figure is a png with content."""
    import matplotlib.image

    _, out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["figures"]) == EXPECTED_FIGURES
    for name in EXPECTED_FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_SIGNATURE, name
        width, height = struct.unpack(">II", data[16:24])
        assert width > 300 and height > 200, name
        pixels = matplotlib.image.imread(out / name)
        assert pixels[..., :3].std() > 0.05, name  # not a blank canvas


def test_frequencies_read_off_the_frf_equal_the_eigenvalues(report):
    """Frequencies read off the frf equal the eigenvalues."""
    _, out, _ = report
    frf = json.loads((out / "summary.json").read_text())["platform_frf"]
    read = [r["frequency_hz"] for r in frf["resonances"]]
    assert np.allclose(read, frf["eigen_coupled_hz"], atol=frf["resolution_hz"])
    assert np.allclose(read, frf["eigen_mechanical_hz"], atol=frf["resolution_hz"])
    grid = [r["peak_hz"] for r in frf["resonances"]]
    assert abs(grid[1] - frf["eigen_coupled_hz"][1]) <= frf["resolution_hz"]


def test_calibrated_runs_meet_the_paper_pairs(report):
    """Calibrated runs meet the paper pairs."""
    _, out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    for name, cal in summary["calibrations"].items():
        assert max(abs(v) for v in cal["frf_vs_target_pct"]) < CALIBRATION_TOLERANCE_PCT, name
        assert cal["identifiable"] and cal["max_relative_residual"] < 1e-9
        assert (out / cal["robot_file"]).is_file()
    table = summary["frequency_table"]["this robot"]
    assert table[0]["paper_20sim_vs_adams_pct"] == pytest.approx(2.45, abs=0.005)
    assert table[1]["paper_20sim_vs_adams_pct"] == pytest.approx(1.24, abs=0.005)


def test_moves_section_compares_one_move_at_reduced_resolution(report):
    """One move, no plan (reduced); the equal-time pair arrives together; its table in the md."""
    _, out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    entry = summary["motion"]
    assert entry["loop"] == "position" and len(entry["moves"]) == 1
    move = entry["moves"][0]
    assert move["name"] == "short, centre" and move["planned"] is None
    assert move["shaped"]["duration_s"] == pytest.approx(move["scurve"]["duration_s"], abs=1e-12)
    assert move["shaped"]["peak_voltage_v"] < entry["limits"]["voltage_v"]
    assert "motion" not in summary.get("not_applicable", {})
    assert STAGES[-2] in summary["stage_times_s"]
    md = (out / "summary.md").read_text()
    assert "## Moves: S-curve, input-shaped and planned" in md and "| short, centre |" in md


def test_every_trend_has_a_verdict_a_figure_and_a_reason(report):
    """Every trend has a verdict a figure and a reason."""
    _, out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    md = (out / "summary.md").read_text()
    assert len(summary["trends"]) == 8
    for t in summary["trends"]:
        assert t["verdict"] in (AGREES, PARTLY, DISAGREES)
        assert t["reason"] and t["figures"]
        assert all(f in summary["figures"] for f in t["figures"])
        assert t["reason"][:40] in md


def test_relative_deviation_is_the_papers():
    """Relative deviation is the papers."""
    assert relative_deviation_pct(234.7, 229.09) == pytest.approx(2.4488, abs=1e-4)
    assert relative_deviation_pct(531.3, 524.80) == pytest.approx(1.2386, abs=1e-4)


def test_read_resonances_finds_two_known_modes_on_a_background():
    """Read resonances finds two known modes on a background."""
    # two modes, one weak on the flank of a strong one, plus a static background
    f1, f2, z1, z2 = 214.8, 595.0, 0.005, 0.0003
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1, :2] = [-w1**2, -2 * z1 * w1]
    a[3, 2:] = [-w2**2, -2 * z2 * w2]
    model = LinearModel(a, np.array([[0.0], [1e-3], [0.0], [1.0]]),
                        np.array([[1.0, 0.0, 1.0, 0.0]]), np.array([[1e-9]]))
    freqs = np.arange(1.0, 1000.0, 0.25)
    h = model.frequency_response(freqs)[:, 0, 0]
    res = read_resonances(freqs, h, 2, lambda x: model.frequency_response(x)[:, 0, 0])
    assert [r.frequency_hz for r in res] == pytest.approx([f1, f2], abs=0.25)
    assert res[1].peak_magnitude >= np.max(np.abs(h))
    with pytest.raises(ValueError, match="fewer than 3"):
        read_resonances(freqs, h, 3)


def test_step_metrics_of_a_first_order_lag():
    """Step metrics of a first order lag."""
    t = np.linspace(0.0, 10.0, 100001)
    rise, settle, over = step_metrics(t, 1.0 - np.exp(-t), 1.0)
    assert rise == pytest.approx(np.log(9.0), abs=1e-3)
    assert settle == pytest.approx(np.log(50.0), abs=1e-3)
    assert over == pytest.approx(0.0, abs=1e-6)


def test_report_tunes_gains_beyond_the_papers_best_set(report):
    """The tuned gains meet every stated limit and beat the paper's best set on bandwidth."""
    _, out, _ = report
    tuning = json.loads((out / "summary.json").read_text())["tuning"]
    assert tuning["tuned"]["feasible"]
    assert all(c["satisfied"] for c in tuning["tuned"]["checks"])
    assert tuning["tuned"]["bandwidth_hz"] > tuning["paper_best"]["bandwidth_hz"]
    assert tuning["bandwidth_ratio"] > 1.0
    assert (out / tuning["robot_file"]).is_file()
    assert "Controller tuning" in (out / "summary.md").read_text()


REPORT_LITERALS = {
    "frequency_table": [[214.80939438073906, 595.0572872147455],
                        [234.71807567690308, 531.3431141135715],
                        [229.11118587089751, 524.844910275228]],
    "servo_bandwidth_hz": [299.0377683839972, 416.69600049713245, 507.8328024230446,
                           0.7263127353666289, 0.9722477802655481, 1.2196092500646285],
    "servo_phase_margin_deg": [8.909218115887882, 6.7879267235947225, 5.682944002537965,
                               89.12539969012573, 88.84328564901966, 88.56889101420302],
    "rise_time_s": [0.0009481429974082679, 0.000655501788247005, 0.0005291986271682661,
                    0.48147785884771527, 0.360011881911945, 0.2864306227338114],
    "overshoot_pct": [56.603930505871446, 70.09561137979115, 76.34300470515585],
    "platform": [[214.80939438073906, 0.005119414819599388, 8.091811260759291e-08],
                 [595.0572872147455, 0.0002555926229919397, 9.371077266352729e-05]],
    "eigen_hz": [214.79114395669973, 595.0268093961861, 214.8013179323242, 595.0572872114516],
    "psd_hz": [214.80939438073906, 595.0572872147455, 214.76583325790074, 595.0881612251148,
               214.77374948477882, 595.1260952980994, 214.8141752808543, 595.0585416731079,
               214.81178032075056, 595.0579132157056, 214.80939438073906, 595.0572872147455],
    "sweep_max_m": 2.216665989468341e-06,
    "calibrated": [0.005178349247782961, 0.03369807709876291, 0.005110541660670766,
                   0.03410841612605498],
    "tuned": [98130.56233854778, 0.06905284418578339, 0.0017275031313338715,
              15.611482587597365],
}
"""The reduced report's summary.json numbers before the report took any robot kind
(main cc0f858, where the rotary and URDF paths did not exist): the linear Delta's
report must not change. Equal to the last bit when captured on the branch."""

REPORT_REL = 1e-9
"""Relative tolerance of those numbers (the closed-form and linear-algebra paths are
deterministic; 1e-9 leaves room for a BLAS of another build)."""

TUNED_REL = 1e-6
"""The tuned gains: SLSQP's end point moves with round-off in its gradients (its ftol
1e-10 on log f_b), so held looser."""


def test_linear_delta_report_numbers_are_unchanged(report):
    """The paper's robot: summary.json's numbers as before any other robot kind."""
    _, out, _ = report
    s = json.loads((out / "summary.json").read_text())
    assert s["paper_robot"] is True and "not_applicable" not in s
    got = {
        "frequency_table": [[r["model_hz"] for r in rows]
                            for rows in s["frequency_table"].values()],
        "servo_bandwidth_hz": [r["bandwidth_hz"] for loop in ("velocity", "position")
                               for r in s["servo_frequency_responses"][loop]],
        "servo_phase_margin_deg": [r["phase_margin_deg"] for loop in ("velocity", "position")
                                   for r in s["servo_frequency_responses"][loop]],
        "rise_time_s": [r["rise_time_s"] for loop in ("velocity", "position")
                        for r in s["step_responses"][loop]],
        "overshoot_pct": [r["overshoot_pct"] for r in s["step_responses"]["velocity"]],
        "platform": [[r["frequency_hz"], r["damping_ratio"], r["peak_compliance_m_per_n"]]
                     for r in s["platform_frf"]["resonances"]],
        "eigen_hz": s["platform_frf"]["eigen_mechanical_hz"]
        + s["platform_frf"]["eigen_coupled_hz"],
        "psd_hz": [r["frequency_hz"] for key in ("velocity_sets", "position_gains")
                   for e in s["platform_psd"][key] for r in e["resonances"]],
        "sweep_max_m": s["sweep"]["max_platform_z_m"],
        "calibrated": [v for c in s["calibrations"].values() for v in c["parameters"].values()],
    }
    for key, value in got.items():
        np.testing.assert_allclose(value, REPORT_LITERALS[key], rtol=REPORT_REL, err_msg=key)
    tuned = s["tuning"]["tuned"]
    np.testing.assert_allclose([tuned["gains"][k] for k in ("kpp", "kpv", "tiv")]
                               + [tuned["bandwidth_hz"]], REPORT_LITERALS["tuned"],
                               rtol=TUNED_REL)
    assert [r["overshoot_pct"] for r in s["step_responses"]["position"]] == [0.0, 0.0, 0.0]
