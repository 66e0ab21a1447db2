"""The real-time path: symbolic KKT solve, RK4 step rule, RK4 vs IDAS, compiled chunk.

Also the RK4 free vibration against the linear model, and ``simulate --method rk4``.
"""

import math

import casadi as ca
import numpy as np
import pytest
from oscillator import rk4_oscillator

from pinflex.cli.main import main
from pinflex.coupled import fixed_step
from pinflex.coupled.free_vibration import free_vibration
from pinflex.coupled.kkt import cholesky, cholesky_solve, diagonal_blocks, solve_constrained
from pinflex.coupled.simulate import reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError
from pinflex.motion.trajectories import trajectory_by_name

SOLVE_REL = 1e-11
"""Symbolic Schur-complement solve vs numpy's LU of the KKT matrix (both exact; ~1e-14 seen,
the KKT matrix's condition number ~1e4 sets the margin)."""

RK4_VS_BDF_M = 1e-9
"""Platform position, RK4 (the default step, ~0.1 ms) vs IDAS at rtol 1e-8 over 20 ms of the
pick-and-place cycle [m]: ~5e-12 seen; 1e-9 m is the loop-closure accuracy target."""

FREQUENCY_REL = 1e-3
"""Simulated vs linear free-vibration frequency (the 0.1 % target); RK4's step rule bounds
its own error by 9.5e-4 on the fastest mode, the platform mode sees ~(0.37/0.6)^4 of it."""


@pytest.fixture(scope="module")
def stabilised():
    """The linear Delta's position-loop coupled system, Baumgarte rate 500 1/s."""
    return CoupledSystem(Delta(), "position", baumgarte_rate=500.0)


@pytest.fixture(scope="module")
def cycle(stabilised):
    """The pick-and-place cycle's starting operating point and reference function."""
    cs = stabilised
    traj = trajectory_by_name("pick_and_place", cs.params)
    op = cs.operating_point(traj.sample(0.0)[0])
    return op, reference_function(cs, op, traj)


def test_cholesky_solve_matches_numpy():
    """The symbolic Cholesky factor and solve equal numpy's on a random SPD 6x6 to 1e-13."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6))
    spd = a @ a.T + 6 * np.eye(6)
    b = rng.normal(size=(6, 2))
    sym = ca.SX.sym("a", 6, 6)
    rhs = ca.SX.sym("b", 6, 2)
    low = cholesky(sym)
    f = ca.Function("f", [sym, rhs], [low, cholesky_solve(low, rhs)])
    low_n, x = (np.array(o) for o in f(spd, b))
    assert np.allclose(low_n, np.linalg.cholesky(spd), rtol=0, atol=1e-13)
    assert np.allclose(x, np.linalg.solve(spd, b), rtol=0, atol=1e-13)


def test_mass_matrix_blocks_are_the_subtrees(stabilised):
    """The mass matrix's diagonal blocks: platform x, y, z, its rotations, 13 per chain."""
    sm = stabilised.mechanism
    mass = sm.function(sm.q, sm.eta, sm.v, sm.etad)[0]
    sizes = sorted(len(b) for b in diagonal_blocks(ca.sparsify(mass).sparsity()))
    # platform x, y, z (decoupled masses), its rotations, and per chain the slider, two rods
    # (2 U-joint angles and 4 modal coordinates each): 1 + 2 (2 + 4) = 13
    assert sizes == [1, 1, 1, 3, 13, 13, 13]


def test_symbolic_kkt_solve_matches_lu(stabilised):
    """The symbolic Schur-complement KKT solve equals numpy's LU of the KKT matrix to SOLVE_REL."""
    cs = stabilised
    sm = cs.mechanism
    args = [sm.q, sm.eta, sm.v, sm.etad]
    mass, _, _, jac, _ = sm.function(*args)
    r_f, r_c = ca.SX.sym("rf", sm.nx), ca.SX.sym("rc", jac.size1())
    acc, lam = solve_constrained(mass, jac, r_f, r_c)
    f = ca.Function("f", [*args, r_f, r_c], [acc, lam, mass, jac])
    op = cs.operating_point(np.array([0.02, -0.01, 0.03]))
    rng = np.random.default_rng(1)
    x = op.x.copy()
    x[cs.idx_v] = rng.normal(size=cs.nv)
    x[cs.idx_eta] += 1e-4 * rng.normal(size=cs.nf)
    state = [x[cs.idx_q], x[cs.idx_eta], x[cs.idx_v], x[cs.idx_etad]]
    rf, rc = rng.normal(size=sm.nx), rng.normal(size=jac.size1())
    a_n, l_n, m_n, j_n = (np.array(o) for o in f(*state, rf, rc))
    nc = j_n.shape[0]
    kkt = np.block([[m_n, -j_n.T], [j_n, np.zeros((nc, nc))]])
    ref = np.linalg.solve(kkt, np.concatenate([rf, rc]))
    assert np.max(np.abs(a_n.ravel() - ref[:sm.nx])) <= SOLVE_REL * np.max(np.abs(ref[:sm.nx]))
    assert np.max(np.abs(l_n.ravel() - ref[sm.nx:])) <= SOLVE_REL * np.max(np.abs(ref[sm.nx:]))


def test_explicit_rhs_equals_the_dae_solution(stabilised):
    """The explicit right-hand side equals the DAE's state derivative to SOLVE_REL."""
    cs = stabilised
    op = cs.operating_point(np.array([-0.03, 0.02, 0.04]))
    u = op.u.copy()
    u[:3] += np.array([1e-4, -2e-4, 3e-4])
    xdot = np.array(cs.rhs(op.x, u)[0]).ravel()
    ref = cs.state_derivative(op.x, u)
    assert np.max(np.abs(xdot - ref)) <= SOLVE_REL * np.max(np.abs(ref))


def test_rk4_frequency_error_bound():
    """The constant of the step rule: RK4's phase error at omega h = MAX_OMEGA_H is < 1e-3."""
    z = 1j * fixed_step.MAX_OMEGA_H
    amp = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    assert abs(np.angle(amp) / fixed_step.MAX_OMEGA_H - 1.0) < 9.5e-4
    z = 1j * fixed_step.RK4_STABILITY_LIMIT
    assert abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) == pytest.approx(1.0, abs=1e-12)


def test_substeps_rule_and_errors():
    """The fewest substeps with rho h <= MAX_OMEGA_H; a max_step unstable or negative is refused."""
    rho, dt = 5494.0, 2e-4
    n = fixed_step.substeps_for(rho, dt)
    assert n == 2 and rho * dt / n <= fixed_step.MAX_OMEGA_H < rho * dt / (n - 1)
    assert fixed_step.substeps_for(rho, dt, max_step=5e-5) == 4
    with pytest.raises(ConfigError, match="max_step"):
        fixed_step.substeps_for(rho, dt, max_step=1e-3)  # rho h = 5.5: unstable
    with pytest.raises(ConfigError, match="max_step"):
        fixed_step.substeps_for(rho, dt, max_step=-1.0)


def test_rule_resolves_the_output_band_and_keeps_the_rest_stable():
    """Modes under the output's Nyquist rate get omega h <= 0.6, faster ones rho h <= 1.0."""
    resolved, rho, dt = 2 * math.pi * 2470.0, 2 * math.pi * 3590.0, 2e-4  # flexible arms
    n = fixed_step.substeps_for(rho, dt, resolved=resolved)
    h = dt / n
    assert n == 6 and resolved * h <= fixed_step.MAX_OMEGA_H < resolved * dt / (n - 1)
    assert rho * h <= fixed_step.MAX_UNRESOLVED_OMEGA_H
    assert fixed_step.substeps_for(rho, dt) == 8  # every mode to 0.1 %: the old rule
    # the stability bound governs when the fast mode is far above the resolved band
    n = fixed_step.substeps_for(20 * resolved, dt, resolved=resolved)
    assert 20 * resolved * dt / n <= fixed_step.MAX_UNRESOLVED_OMEGA_H < 20 * resolved * dt / (
        n - 1)
    with pytest.raises(ConfigError, match="resolved rate"):
        fixed_step.substeps_for(rho, dt, resolved=float("nan"))


def test_rk4_amplification_is_what_the_step_does():
    """R(i omega h) in closed form against RK4 run on an oscillator; the stated error bounds."""
    omega, h, steps = 2 * math.pi * 3590.0, 1.0 / (2 * math.pi * 3590.0), 50  # omega h = 1
    state, phasor = rk4_oscillator(omega, h, steps)
    np.testing.assert_allclose(state, [phasor.real, phasor.imag], rtol=0, atol=1e-13)
    assert abs(phasor) < 0.8  # 50 steps at omega h = 1 damp it (0.61 % per radian)
    for omega_h in np.linspace(0.05, fixed_step.MAX_UNRESOLVED_OMEGA_H, 40):
        r = fixed_step.rk4_amplification(1j * omega_h)
        assert -5.6e-3 <= np.angle(r) / omega_h - 1.0 < 0.0  # at most 0.56 % low
        assert 0.0 < -math.log(abs(r)) / omega_h <= 6.2e-3  # numerical damping ratio


def test_spectral_radius_is_the_fastest_rod_mode(stabilised):
    """The spectral radius at home is the second rod bending mode, 850-900 Hz (~874 Hz)."""
    rho = fixed_step.spectral_radius(stabilised, stabilised.operating_point(np.zeros(3)))
    assert 2 * math.pi * 850.0 < rho < 2 * math.pi * 900.0  # second rod bending, ~874 Hz


def test_rk4_matches_idas_through_the_cycle(stabilised, cycle):
    """RK4 equals IDAS (rtol 1e-8) over 20 ms of the cycle to RK4_VS_BDF_M, loops closed to 1e-9."""
    cs = stabilised
    op, cmd = cycle
    rk4 = simulate(cs, 0.02, op, cmd, method="rk4")
    bdf = simulate(cs, 0.02, op, cmd, rtol=1e-8, atol=1e-11)
    assert rk4.method == "rk4" and rk4.rk4_step == pytest.approx(1e-4)
    assert np.max(np.abs(rk4.y[:, :3] - bdf.y[:, :3])) < RK4_VS_BDF_M
    assert np.max(rk4.loop_residual) < 1e-9
    assert rk4.output("platform_z")[-1] > rk4.output("platform_z")[0]  # lifting


def test_loops_stay_closed_through_the_whole_cycle(stabilised, cycle):
    """The issue's 1e-9 m over the whole pick-and-place cycle (0.5 s; ~2e-12 m seen)."""
    cs = stabilised
    op, cmd = cycle
    traj = trajectory_by_name("pick_and_place", cs.params)
    res = simulate(cs, traj.duration, op, cmd, method="rk4", sample_rate_hz=5000)
    assert np.max(res.loop_residual) < 1e-9
    pose = np.array(traj.sample(res.t)[0])
    assert np.ptp(res.output("platform_z")) > 0.5 * np.ptp(pose[:, 2])  # it did move


def test_rk4_free_vibration_frequency(stabilised):
    """RK4's 590-600 Hz drive mode to FREQUENCY_REL; its decay, physical plus RK4's, to 2 %."""
    fv = free_vibration(stabilised, stabilised.operating_point(np.zeros(3)), duration=0.03,
                        method="rk4")
    assert 590.0 < fv.linear_hz < 600.0  # the symmetric drive mode
    assert fv.relative_error < FREQUENCY_REL
    # RK4 adds the numerical decay -ln|R(i omega h)| / h (~0.19 1/s here, on 0.96 1/s of
    # physical decay): the simulated decay is their sum
    h = fv.result.rk4_step
    z = 2j * math.pi * fv.linear_hz * h
    numerical = -math.log(abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)) / h
    assert fv.simulated_decay == pytest.approx(fv.linear_decay + numerical, rel=0.02)


def test_compiled_chunk_equals_the_vm_and_is_cached(stabilised, cycle, tmp_path, monkeypatch):
    """The compiled RK4 chunk equals the CasADi VM bit for bit, and is cached as one library."""
    monkeypatch.setenv("PINFLEX_CACHE", str(tmp_path))
    cs = stabilised
    op, cmd = cycle
    vm = simulate(cs, 0.004, op, cmd, method="rk4")
    compiled = simulate(cs, 0.004, op, cmd, method="rk4", jit=True)
    assert len(list(tmp_path.glob("rk4_chunk_*.so"))) == 1
    np.testing.assert_array_equal(compiled.x, vm.x)  # no FMA contraction: the same roundings
    np.testing.assert_array_equal(compiled.y, vm.y)


def test_bad_method_options_are_config_errors(stabilised):
    """An unknown method, or max_step with the default (IDAS) method, is a ConfigError."""
    with pytest.raises(ConfigError, match="method"):
        simulate(stabilised, 0.001, method="euler")
    with pytest.raises(ConfigError, match="max_step"):
        simulate(stabilised, 0.001, max_step=1e-4)


def test_cli_simulate_rk4(tmp_path, capsys):
    """`pinflex simulate --method rk4` reports rk4 and stores the method and its 0.1 ms step."""
    traj = tmp_path / "step.toml"
    traj.write_text('name = "step"\nstart = [0.0, 0.0, 0.0]\ntarget = [0.0, 0.0, 1e-6]\n')
    out = tmp_path / "out.npz"
    assert main(["simulate", "--trajectory", str(traj), "--duration", "0.002", "--out",
                 str(out), "--method", "rk4", "--json"]) == 0
    import json

    summary = json.loads(capsys.readouterr().out)
    assert summary["method"] == "rk4"
    data = np.load(out)
    assert str(data["method"]) == "rk4" and float(data["rk4_step"]) == pytest.approx(1e-4)
