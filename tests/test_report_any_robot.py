"""``pinflex report`` on robots that are not the paper's: the rotary Delta and a URDF robot.

One quick-resolution report of each (module fixtures): files, the platform x, y and z
resonances of the frequency table against the coupled eigenvalues of ``pinflex modes
--coupled`` and against FRF peaks computed here on a dense grid, no paper columns, the
URDF path against its kind, bad input.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import rotary_and_urdf, run_cli

from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.system import CoupledSystem
from pinflex.robot_file import load_robot_file

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

COUPLED_FIGURES = {
    "fig15_velocity_loop_step.png", "fig16_velocity_loop_step_psd.png",
    "fig18_position_loop_step.png", "fig19_position_loop_step_psd.png",
    "fig20_sweep_signal.png", "fig21_platform_z_frf.png",
    "fig23_platform_psd_velocity_sets.png", "fig24_platform_psd_position_gains.png",
}
"""The figures of every robot (with the mechanism)."""

LUMPED_FIGURES = {"fig14_velocity_loop_frf.png", "fig17_position_loop_frf.png"}
"""The figures without the mechanism: robots with a lumped load only (the Delta kinds)."""

EIGEN_REL = 1e-3
"""A two-pole fit's natural frequency against the coupled eigenvalue |lambda|/2pi: the fit
window holds the neighbouring modes' tails (a cubic background), ~zeta^2 ~ 1e-3 at the
damping ratios seen (0.01-0.03); observed <= 3e-4."""

FRF_DF_HZ = 0.25
"""The quick resolution's FRF spacing [Hz]: a peak read off it is within one spacing."""

HOME = (0.0, 0.0, -0.55)
"""The rotary Delta's home pose [m]."""


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """Quick reports of the rotary Delta and of its URDF through ``[robot] urdf``."""
    d = tmp_path_factory.mktemp("reports")
    rotary, generic = rotary_and_urdf(d)
    result = {}
    for name, config in (("rotary", rotary), ("urdf", generic)):
        out = d / name
        status, _, err = run_cli("report", "--config", str(config), "--out", str(out),
                              "--resolution", "quick", "--no-progress")
        assert status == 0, err
        result[name] = (config, out, json.loads((out / "summary.json").read_text()))
    return result


@pytest.fixture(scope="module")
def coupled_eigen(reports):
    """``pinflex modes --coupled --json`` at the home pose of the rotary Delta [Hz]."""
    status, out, _ = run_cli("modes", "--config", str(reports["rotary"][0]), "--coupled",
                          "--json")
    assert status == 0
    return np.array(json.loads(out)["frequencies_hz"])


@pytest.mark.parametrize("name, figures", [("rotary", COUPLED_FIGURES | LUMPED_FIGURES),
                                           ("urdf", COUPLED_FIGURES)])
def test_figures_and_summaries_exist(reports, name, figures):
    """Every figure is a PNG; no calibrated robot files, no calibration figure."""
    _, out, summary = reports[name]
    assert set(summary["figures"]) == figures
    for fig in figures:
        data = (out / fig).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 5000, fig
    assert (out / "summary.md").is_file()
    assert not list(out.glob("calibrated_*")) and not (out / "calibration_platform_z_frf.png"
                                                        ).exists()
    if name == "urdf":
        assert "lumped load" in summary["not_applicable"]["servo_frequency_responses"]


def test_frequency_table_has_x_y_z_resonances_of_the_coupled_modes(reports, coupled_eigen):
    """Each row's frequency is a coupled eigenvalue of ``pinflex modes --coupled``."""
    table = reports["rotary"][2]["frequency_table"]
    assert set(table) == {"platform_x", "platform_y", "platform_z"}
    for axis, rows in table.items():
        assert rows, axis
        for row in rows:
            nearest = coupled_eigen[np.argmin(np.abs(coupled_eigen - row["model_hz"]))]
            assert row["model_hz"] == pytest.approx(nearest, rel=EIGEN_REL), (axis, row)
            assert row["coupled_eigen_hz"] == pytest.approx(nearest, rel=1e-9)
    # the symmetric robot at its home pose: x and y alike
    for rx, ry in zip(table["platform_x"], table["platform_y"], strict=True):
        assert rx["model_hz"] == pytest.approx(ry["model_hz"], rel=1e-9)


def test_frequency_table_peaks_are_the_frf_peaks(reports):
    """Each row's peak is the local maximum of |H| computed here on a 100x denser grid."""
    config, _, summary = reports["rotary"]
    lm = coupled_linear_model(CoupledSystem(load_robot_file(config), "position"),
                              np.array(HOME))
    for axis in "xyz":
        for row in summary["frequency_table"][f"platform_{axis}"]:
            f = row["peak_hz"] + np.linspace(-2.0, 2.0, 1601)
            h = np.abs(lm.frequency_response(f, f"platform_force_{axis}", f"platform_{axis}"))
            k = int(np.argmax(h))
            assert 0 < k < f.size - 1  # a local maximum inside the window
            assert abs(f[k] - row["peak_hz"]) <= FRF_DF_HZ, (axis, row)
            assert row["peak_compliance_m_per_n"] == pytest.approx(h[k], rel=1e-4)


def test_no_paper_columns_calibrations_or_trends(reports):
    """The paper's 20-sim/ADAMS columns, calibrations and trend verdicts are left out."""
    for _, out, summary in reports.values():
        assert summary["paper_robot"] is False
        assert summary["calibrations"] == {} and summary["trends"] == []
        for rows in summary["frequency_table"].values():
            for row in rows:
                assert not any("paper" in key or "20sim" in key or "adams" in key for key in row)
        assert summary["tuning"] is None and "tuning" in summary["not_applicable"]
        assert summary["motion"] is None and "quick" in summary["not_applicable"]["motion"]
        assert {"calibrations", "trends", "frequency_table_paper_columns"} <= set(
            summary["not_applicable"])
        text = (out / "summary.md").read_text().split("## Left out on this robot")
        assert len(text) == 2 and "platform_x" in text[0]
        assert "20-sim" not in text[0] and "ADAMS" not in text[0]  # only in the reasons
        assert summary["platform_frf"]["eigen_mechanical_hz"]  # nearest mechanical modes


def test_gain_sets_follow_the_papers_pattern_around_the_robots_gains(reports):
    """Velocity sets (k_pv, T_iv) x 1, 2, 3 and k_pp x 0.6, 0.8, 1 of the rotary defaults."""
    steps = reports["rotary"][2]["step_responses"]
    assert [s["gains"] for s in steps["velocity"]] == [
        {"control.kpv": pytest.approx(v), "control.tiv": pytest.approx(t)}
        for v, t in ((1.0, 0.01), (2.0, 0.02), (3.0, 0.03))]
    assert [s["gains"]["control.kpp"] for s in steps["position"]] == pytest.approx(
        [2400.0, 3200.0, 4000.0])
    assert {s["output"] for s in steps["position"]} == {"arm_1"}


def test_urdf_report_equals_its_kinds(reports):
    """The rotary Delta through ``[robot] urdf`` gives its kind's numbers (models to ~1e-15)."""
    kind, generic = reports["rotary"][2], reports["urdf"][2]
    for axis, rows in kind["frequency_table"].items():
        for a, b in zip(rows, generic["frequency_table"][axis], strict=True):
            assert b["model_hz"] == pytest.approx(a["model_hz"], rel=1e-9)
            assert b["damping_ratio"] == pytest.approx(a["damping_ratio"], rel=1e-6)
    for loop in ("velocity", "position"):
        for a, b in zip(kind["step_responses"][loop], generic["step_responses"][loop],
                        strict=True):
            assert b["rise_time_s"] == pytest.approx(a["rise_time_s"], rel=1e-9)
    assert generic["pose"] == pytest.approx(kind["pose"], abs=1e-12)


def test_bad_input_exits_2_naming_the_key(tmp_path):
    """An unknown kind, and a key of another kind: exit 2, nothing written."""
    bad = tmp_path / "bad.toml"
    bad.write_text('[robot]\nkind = "scara"\n')
    status, _, err = run_cli("report", "--config", str(bad), "--out", str(tmp_path / "r"))
    assert status == 2 and "robot.kind" in err and "scara" in err
    other = tmp_path / "other.toml"
    other.write_text('[robot]\nkind = "rotary_delta"\n[slider]\nmass = 1.0\n')
    status, _, err = run_cli("report", "--config", str(other), "--out", str(tmp_path / "s"))
    assert status == 2 and "slider" in err and "linear_delta" in err
    assert not (tmp_path / "r").exists() and not (tmp_path / "s").exists()
