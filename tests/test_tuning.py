"""Cascade gain tuning: exact gradients, a known optimum, independent re-check, CLI."""

import concurrent.futures as cf
import json
import math

import casadi as ca
import numpy as np
import pytest
import scipy.optimize
from tuning_checks import gradients_checked

from pinflex.cli.main import main
from pinflex.coupled.linearization import coupled_linear_model, coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.linear.analysis import bandwidth_hz, margins, modal_summary
from pinflex.linear.model import LinearModel
from pinflex.params import DeltaParameters, load_parameters
from pinflex.servo.control import Block, PositionP, Series, VelocityPI
from pinflex.sweep.engine import RunOptions
from pinflex.sweep.workspace_map import make_grid
from pinflex.tuning.loops import GainLoop
from pinflex.tuning.optimize import (
    GainBounds,
    TuningLimits,
    TuningProblem,
    clamped_compliance,
    tune,
    worst_poses,
)

POSE = np.array([0.02, -0.03, -0.05])
"""An off-centre pose (the chains differ)."""

GAINS = np.log([3.0e4, 0.8, 0.01])
"""Log gains (k_pp, k_pv, T_iv) away from the paper's, with every crossover present."""

FD_STEP = 1e-5
"""Central-difference step in log gain (truncation ~h^2 ~ 1e-10, round-off ~1e-11/h)."""

FD_REL = 1e-5
"""Gradient vs central differences: 1e-5 relative to the row's scale (9e-6 worst observed,
the compliance peak's T_iv entry, ~1e-3 of the row, whose location is refined to 1e-13)."""

MODEL_REL = 1e-5
"""GainLoop vs the CoupledSystem's own closed loop: two assemblies of one model; the FRF
is modal (eigenvector condition ~1e3), ~3e-6 observed on a cross-chain entry."""

FD_ABS = 2e-6
"""Absolute floor of that check in normalised constraint units: eigenvalue round-off
(~1e-15 of |lambda|, so 1e-15 in zeta, 1e-11 after the 1e-4 damping scale) over 2h."""

LIMIT_TOL = 1e-6
"""Relative tolerance of an independent re-check of an active limit."""


LIFTED = {"cascade_ratio": 0.0, "max_sensitivity": 1e9, "max_noise_gain": 1e12, "step_m": 1e-9}
"""The practitioner's limits (cascade order, sensitivity peak, noise gain, voltage of a
step) lifted, for the tests of the bandwidth/margin problem alone."""

LIFTED_CLI = ("--cascade-ratio", "0", "--max-sensitivity", "1e9", "--max-noise-gain", "1e12",
              "--step", "1e-9")


@pytest.fixture(scope="module")
def plant():
    """The default linear Delta's open-loop coupled linear model at POSE."""
    return coupled_linear_model(CoupledSystem(DeltaParameters(), "open"), POSE)


@pytest.fixture(scope="module")
def problem():
    """The default tuning problem (default limits and bounds) at POSE alone."""
    return TuningProblem(DeltaParameters(), [POSE])


def test_gain_loop_is_the_coupled_closed_loop(plant):
    """GainLoop equals the CoupledSystem's position loop: FRFs to MODEL_REL, poles to 1e-8."""
    kpp, kpv, tiv = np.exp(GAINS)
    params = DeltaParameters().with_values(**{"control.kpp": kpp, "control.kpv": kpv,
                                              "control.tiv": tiv})
    ref = coupled_linear_model(CoupledSystem(params, "position"), POSE)
    mine = GainLoop(plant).linear_model(GAINS)
    f = np.geomspace(0.1, 2000.0, 400)
    for i, o in (("position_ref_1", "slider_1"), ("position_ref_2", "slider_3"),
                 ("position_ref_3", "platform_z"), ("platform_force_z", "platform_z")):
        a, b = ref.frequency_response(f, i, o), mine.frequency_response(f, i, o)
        assert np.max(np.abs(a - b)) <= MODEL_REL * np.max(np.abs(a))
    lam_a = np.sort_complex(np.linalg.eigvals(ref.A))
    lam_b = np.sort_complex(np.linalg.eigvals(mine.A))
    assert np.max(np.abs(lam_a - lam_b)) <= 1e-8 * np.max(np.abs(lam_a))


def test_gradients_match_central_differences(problem):
    """Exact objective and limit gradients equal central differences to FD_REL + FD_ABS per row."""
    checked = gradients_checked(problem, GAINS, FD_STEP, FD_REL, FD_ABS)
    assert checked == {"min_damping", "max_peak_ratio", "velocity_phase_margin_deg",
                       "position_phase_margin_deg", "position_gain_margin_db",
                       "velocity_sensitivity_peak", "position_sensitivity_peak",
                       "cascade_ratio", "noise_gain", "step_voltage"}


def test_clamped_compliance_closed_form():
    """Home pose: ds_i = dz, three gearbox springs k_g / l^2 in parallel."""
    p = DeltaParameters()
    plant = coupled_linear_model(CoupledSystem(p, "open"), np.zeros(3))
    expected = p.drive.transmission**2 / (3.0 * p.drive.gear_stiffness)
    # the gravity preload's geometric stiffness shifts it by 4e-6 relative
    assert clamped_compliance(plant) == pytest.approx(expected, rel=1e-4)


def test_known_optimum_gain_margin_binds():
    """A known optimum: the k_pp where the position-loop gain margin is 6 dB.

    k_pv, T_iv fixed at the paper's and only that margin limited: the bandwidth grows with
    k_pp and the margin falls; the optimum is found independently by bisection with
    analysis.margins on the broken loop.
    """
    limits = TuningLimits(min_damping=0.0, max_peak_ratio=1e9, min_gain_margin_db=6.0,
                          min_velocity_phase_margin_deg=0.0, min_position_phase_margin_deg=0.0,
                          **LIFTED)
    bounds = GainBounds(kpp=(1e3, 1e7), kpv=(2.0, 2.0), tiv=(0.02, 0.02))
    prob = TuningProblem(DeltaParameters(), [np.zeros(3)], limits, bounds)
    res = tune(prob, starts=[(1e4, 2.0, 0.02)])
    cut = prob.poses[0].position[0]  # chain 1's broken position loop (all equal at home)

    def gm(log_kpp: float) -> float:
        loop = cut.linear_model(np.array([log_kpp, math.log(2.0), math.log(0.02)]))
        return margins(loop, f_min_hz=1e-2, f_max_hz=1e4).gain_margin_db - 6.0

    # bracket by a factor 2 about the tuned value; the bisection itself is independent
    found = math.log(res.tuned.gains["kpp"])
    kpp_star = math.exp(scipy.optimize.brentq(gm, found - 0.7, found + 0.7, xtol=1e-10))
    assert res.tuned.gains["kpp"] == pytest.approx(kpp_star, rel=1e-6)
    assert res.limiting == "position_gain_margin_db"
    assert res.tuned.bandwidth_hz > res.start.bandwidth_hz


class _Adder(Block):
    """``out = a + b`` (injects a disturbance into a named controller signal)."""

    def __init__(self, a: str, b: str, out: str) -> None:
        self.input_names, self.output_names = (a, b), (out,)

    def _derivative(self, z, w):
        return ca.SX(0, 1)

    def _output(self, z, w):
        return w[0] + w[1]


def _injection_systems(params):
    """The coupled system with a disturbance injected per chain.

    Into the voltage (velocity loops closed, position loops open) and into the speed
    command (full cascade).
    """
    c = params.control
    vel = Series(VelocityPI(c.kpv, c.tiv, output="pi_voltage"),
                 _Adder("pi_voltage", "voltage_disturbance", "voltage"))
    pos = Series(PositionP(c.kpp, output="p_speed"),
                 _Adder("p_speed", "speed_disturbance", "speed_ref"), VelocityPI(c.kpv, c.tiv))
    return CoupledSystem(params, "velocity", vel), CoupledSystem(params, "position", pos)


def _loops_from_injection(params, systems, pose):
    """L(f) of every chain's velocity and position loop, from the injected disturbances.

    Velocity: v = d + u_pi, u_pi = -L v, so L = d / v - 1 (v the armature voltage).
    Position: w_ref = d - k_pp s, s = G w_ref, so T = k_pp s / d = L / (1 + L).
    """
    kpp = params.control.kpp
    lm_v, lm_p = (coupled_linear_model(cs, pose) for cs in systems)
    loops = []
    for chain in (1, 2, 3):
        sv = lm_v.select(f"voltage_disturbance_{chain}", f"armature_voltage_{chain}")
        sp = lm_p.select(f"speed_disturbance_{chain}", f"slider_{chain}")
        loops.append(("velocity", chain,
                      lambda f, sv=sv: 1.0 / sv.frequency_response(f)[:, 0, 0] - 1.0))
        loops.append(("position", chain,
                      lambda f, sp=sp: (t := kpp * sp.frequency_response(f)[:, 0, 0]) / (1 - t)))
    return loops


def test_cli_tunes_and_gains_meet_every_limit_independently(tmp_path, capsys):
    """`tune`'s written gains meet every limit, rechecked by modes, FRFs, injection to LIMIT_TOL."""
    out = tmp_path / "tuned.toml"
    status = main(["tune", "--out", str(out), "--worst", "0",
                   "--extra-pose", *map(str, POSE), "--json"])
    assert status == 0
    result = json.loads(capsys.readouterr().out)
    tuned, paper = result["tuned"], result["paper_best"]
    assert tuned["feasible"] and result["limiting"]
    assert tuned["bandwidth_hz"] > 10.0 * paper["bandwidth_hz"]
    assert paper["gains"] == {"kpp": 10000.0, "kpv": 2.0, "tiv": 0.02}
    lim = TuningLimits()
    params = load_parameters(out)  # re-check from the written robot file
    assert params.control.kpp == pytest.approx(tuned["gains"]["kpp"], rel=1e-12)
    closed, open_loop = CoupledSystem(params, "position"), CoupledSystem(params, "open")
    systems = _injection_systems(params)
    for pose in (np.zeros(3), POSE):
        lm = coupled_linear_model(closed, pose)
        modes = modal_summary(lm)
        assert np.min(modes.damping_ratios) >= lim.min_damping * (1 - LIMIT_TOL)
        assert np.all(modes.real_poles < 0.0)
        refs = [lm.input_index(f"position_ref_{i}") for i in (1, 2, 3)]
        equal = LinearModel(lm.A, lm.B[:, refs].sum(axis=1, keepdims=True),
                            lm.C[[lm.output_index("platform_z")]], np.zeros((1, 1)))
        bw = bandwidth_hz(equal)
        if not pose.any():
            assert bw == pytest.approx(tuned["bandwidth_hz"], rel=1e-8)
        poles = modes.frequencies_hz
        f = np.unique(np.concatenate([np.geomspace(1.0, 5e3, 4000)] + [
            fk * (1.0 + zk * np.linspace(-4, 4, 81)) for fk, zk in
            zip(poles, modes.damping_ratios, strict=True)]))
        g = np.abs(lm.frequency_response(f, "platform_force_z", "platform_z"))
        open_plant = coupled_linear_model(open_loop, pose)
        assert g.max() <= lim.max_peak_ratio * clamped_compliance(open_plant) * (1 + LIMIT_TOL)
        pm_min = {"velocity": lim.min_velocity_phase_margin_deg,
                  "position": lim.min_position_phase_margin_deg}
        for loop, chain, fn in _loops_from_injection(params, systems, pose):
            m = margins(fn, f_min_hz=1e-2, f_max_hz=1e4, points_per_decade=400)
            assert abs(m.phase_margin_deg) >= pm_min[loop] * (1 - LIMIT_TOL), (loop, chain)
            assert m.gain_margin_db >= lim.min_gain_margin_db * (1 - LIMIT_TOL), (loop, chain)


def test_cli_text_reports_the_comparison(tmp_path, capsys):
    """The text output shows progress, the paper's best set and the limit; the file is written."""
    out = tmp_path / "t.toml"
    status = main(["tune", "--out", str(out), "--worst", "0", "--kpv-range", "0.0416", "0.0416",
                   "--tiv-range", "9.2e-4", "9.2e-4", *LIFTED_CLI])
    captured = capsys.readouterr()
    text = captured.out
    assert "pinflex tune: start 1 of " in captured.err  # a long tuning shows progress
    assert status == 0
    assert "paper best" in text and "limiting:" in text and "vs the paper's best set" in text
    assert out.exists()


def test_cli_infeasible_limits_clear_error(tmp_path, capsys):
    """Limits no gains meet exit 2 naming the option that cannot be met; no file is written.

    The velocity loops do not see k_pp: at the paper's k_pv, T_iv their phase margin is
    8.9 deg whatever k_pp, so no gains of the box meet 30 deg. The box pins k_pp too (at
    the paper's 10 000): every gain fixed by its bounds is a run of no SLSQP iterations,
    the assessment of one set (a free k_pp only adds ~40 s of SLSQP stalled at
    infeasible points, which cannot change the verdict).
    """
    out = tmp_path / "never.toml"
    status = main(["tune", "--out", str(out), "--worst", "0", "--kpp-range", "10000", "10000",
                   "--kpv-range", "2", "2", "--tiv-range", "0.02", "0.02",
                   "--min-velocity-phase-margin", "30", *LIFTED_CLI])
    err = capsys.readouterr().err
    assert status == 2
    assert "the limits cannot all be met" in err and "--min-velocity-phase-margin" in err
    assert "(kpp 10000, kpv 2, tiv 0.02) velocity_phase_margin_deg = 8.91" in err
    assert "start 1 of 1 (design pose): 0 iterations, infeasible" in err
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--min-damping", "-0.1"], "--min-damping -0.1: must lie in [0, 1)"),
    (["--max-peak-ratio", "0"], "--max-peak-ratio 0.0: must be a finite number > 0"),
    (["--kpp-range", "10", "1"], "bounds of kpp = (10.0, 1.0): need finite 0 < lower <= upper"),
    (["--worst", "-1"], "--worst -1: must be a whole number >= 0"),
])
def test_cli_bad_options(tmp_path, capsys, args, message):
    """An out-of-range tuning option exits 2 naming the option, the value and the rule."""
    status = main(["tune", "--out", str(tmp_path / "x.toml"), *args])
    assert status == 2
    assert message in capsys.readouterr().err


def test_limits_errors_carry_the_key():
    """A bad TuningLimits value raises a ConfigError naming the key and the value."""
    with pytest.raises(ConfigError, match=r"min_position_phase_margin_deg = 200.0") as exc:
        TuningLimits(min_position_phase_margin_deg=200.0)
    assert exc.value.key == "min_position_phase_margin_deg"


def test_worst_poses_are_the_lowest_first_frequency():
    """worst_poses picks the grid pose of lowest first coupled mode (brute force); 0 picks none."""
    params = DeltaParameters()
    with cf.ThreadPoolExecutor(1) as ex:
        poses = worst_poses(params, 1, (3, 1, 1), RunOptions(executor=ex))
    assert poses.shape == (1, 3)
    grid = make_grid(params, (3, 1, 1))
    cs = CoupledSystem(params, "position")
    f1 = {}
    for p in grid.points()[1]:
        try:
            f1[tuple(p)] = coupled_modes(cs, p, 1).frequencies_hz[0]
        except UnreachablePoseError:
            continue
    assert f1[tuple(poses[0])] == min(f1.values())
    assert worst_poses(params, 0).shape == (0, 3)


@pytest.fixture(scope="module")
def practitioner():
    """The default limits at the home pose (cascade order, sensitivity, noise, step)."""
    prob = TuningProblem(DeltaParameters(), [POSE])
    return prob, tune(prob)


def test_practitioner_limits_hold_independently(practitioner):
    """Cascade order, sensitivity peaks and the step's voltage, checked independently.

    On the broken loops' frequency responses over a dense grid, not the optimiser's figures.
    """
    prob, res = practitioner
    gains = res.tuned.gains
    g = np.log([gains["kpp"], gains["kpv"], gains["tiv"]])
    assert res.tuned.feasible, res.limiting
    pm = prob.poses[0]
    f = np.geomspace(1.0, 3e3, 3001)  # 0.27 % spacing
    for vel, pos in zip(pm.velocity, pm.position, strict=True):
        hv, hp = (c.linear_model(g).frequency_response(f).ravel() for c in (vel, pos))
        # lowest gain crossovers on the grid (to its 0.27 % spacing)
        fv, fp = (f[np.argmax(np.abs(h) < 1.0)] for h in (hv, hp))
        assert fv >= 2.0 * fp * (1 - 6e-3), (fv, fp)  # the velocity loop is the inner, faster
        for h in (hv, hp):
            assert np.max(1.0 / np.abs(1.0 + h)) <= 2.0 * (1 + 1e-6)  # a grid never exceeds
            # the true peak
    u_max = DeltaParameters().drive.supply_voltage
    assert gains["kpv"] * gains["kpp"] * prob.limits.step_m <= u_max * (1 + 1e-9)
    # the tuned cascade is no longer inverted, and still much wider than the paper's set
    assert res.tuned.bandwidth_hz > 10.0 * res.paper_best.bandwidth_hz


def test_tuned_gains_on_the_nonlinear_move(practitioner):
    """The default point_to_point move with the tuned gains (RK4): within the drive limits."""
    from pinflex.cli.tune import _move_check

    _, res = practitioner
    check = _move_check(DeltaParameters(), res.tuned.gains)
    assert check["within_limits"], check
    assert 0.0 < check["peak_voltage_v"] <= check["voltage_limit_v"]


def test_extra_starts_of_the_paper_robot_are_the_absolute_ones(problem):
    """On the paper's kind the extra SLSQP starts are DEFAULT_STARTS themselves."""
    from pinflex.tuning import optimize

    assert optimize.default_starts(problem) == optimize.DEFAULT_STARTS
