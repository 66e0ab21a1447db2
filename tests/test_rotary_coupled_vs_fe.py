"""The coupled rotary Delta against an independent coupled model (issue 12).

The oracle is ``tests/fe_rotary_delta.py``: its own finite-element mechanism
(8 Euler-Bernoulli elements per rod, the rods' own modes damped at the spec's
0.005) with its own drives and cascade controllers, hand-assembled per
frequency (:class:`CoupledFE`), and the spec's lumped servo loop
(:func:`lumped_response`). Nothing of pinflex's model code enters it.

- Coupled modes at the default gains (``pinflex modes --coupled``): every
  oscillatory pair below 600 Hz, frequencies to 3e-4 and damping ratios to
  2e-3 relative at the spec's 3 poses (measured: 1.0e-4 and 6.4e-4). The
  bound on the frequencies is that of the mechanical modes (8.8e-5 against the
  same FE, plus the FE's 8-element discretisation of the rod modes, ~1e-4).
- FRFs off resonance (every frequency at least 10 % away from each coupled mode
  with damping below 0.2) within 1 %: the platform's response vector
  (x, y, z) per platform force and per arm-angle reference, and the direct
  terms pointwise (measured: at most 0.22 %; 0.24 % with elastic rods). Elastic
  rods: up to 400 Hz; above, the rods' axial modes (795 and 965 Hz in the FE)
  dominate, which pinflex's one uniform-stretch axial mode per rod places 0.3 %
  and 1.3 % high.
- The same with the velocity loops alone and with no controller (``--loop
  velocity|open``) at one pose.
- ``pinflex frf`` (magnitude and phase) and ``--no-mechanics`` against the
  lumped load ``J_load`` of the spec.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from fe_rotary_delta import POSES, CoupledFE, FERotaryDelta, RotaryDeltaSpec, lumped_response

from pinflex.cli import main as cli_main
from pinflex.coupled.linearization import coupled_linear_model, coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rotary.robot import RotaryDelta

INPUTS = ["platform_force_x", "platform_force_y", "platform_force_z",
          "position_ref_1", "position_ref_2", "position_ref_3"]
PLATFORM = ["platform_x", "platform_y", "platform_z"]
ARMS = ["arm_1", "arm_2", "arm_3"]
DIRECT = [("platform_force_x", "platform_x"), ("platform_force_y", "platform_y"),
          ("platform_force_z", "platform_z"),
          ("position_ref_1", "arm_1"), ("position_ref_2", "arm_2"), ("position_ref_3", "arm_3")]
MODES_BELOW_HZ = 600.0
FRF_TOLERANCE = 0.01
"""Off resonance within 1 % (issue 12)."""
OFF_RESONANCE = 0.10
"""A frequency is off resonance at least this far (relative) from every lightly damped mode."""
LIGHTLY_DAMPED = 0.2
CASES = [("rigid", name, 600.0) for name in POSES] + [("elastic", "home", 400.0)]


@pytest.fixture(scope="module")
def robots():
    """The coupled rotary Delta of pinflex and the oracle, rods axially rigid and elastic."""
    out = {}
    for axial in ("rigid", "elastic"):
        p = RotaryDeltaParameters()
        p = dataclasses.replace(p, rod=dataclasses.replace(p.rod, axial=axial))
        out[axial] = (CoupledSystem(RotaryDelta(p), "position"),
                      FERotaryDelta(RotaryDeltaSpec(rod_axial=axial), n_elements=8))
    return out


def _oscillatory(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies [Hz] and damping ratios of the pairs, ascending.

    Without the position loops the arm positions are free: zero eigenvalues, which
    round-off may split into a pair of ~1e-9 1/s; below 1e-3 Hz nothing oscillates.
    """
    osc = poles[(poles.imag > 0.0) & (np.abs(poles) > 2.0 * np.pi * 1e-3)]
    freq, zeta = np.abs(osc) / (2.0 * np.pi), -osc.real / np.abs(osc)
    order = np.argsort(freq)
    return freq[order], zeta[order]


@pytest.fixture(scope="module")
def cases(robots):
    """Per case: pinflex's linear model and coupled modes, the oracle and its modes."""
    out = {}
    for axial, name, _ in CASES:
        cs, fe = robots[axial]
        pose = np.array(POSES[name])
        oracle = CoupledFE(fe, pose)
        out[axial, name] = (coupled_linear_model(cs, pose), coupled_modes(cs, pose), oracle,
                            _oscillatory(oracle.poles()))
    return out


@pytest.mark.parametrize(("axial", "name"), [(a, n) for a, n, _ in CASES])
def test_coupled_modes_at_default_gains(cases, axial, name) -> None:
    """Every oscillatory pair below 600 Hz: frequency and damping ratio."""
    _, modes, _, (freq, zeta) = cases[axial, name]
    assert modes.stable
    k = int(np.sum(freq < MODES_BELOW_HZ))
    assert k >= 20 and int(np.sum(modes.frequencies_hz < MODES_BELOW_HZ)) == k
    np.testing.assert_allclose(modes.frequencies_hz[:k], freq[:k], rtol=3e-4)
    np.testing.assert_allclose(modes.damping_ratios[:k], zeta[:k], rtol=2e-3)
    # the drive modes are really coupled: heavily damped servo pairs and the 5e-3 rods
    assert zeta[0] > 0.5 and np.min(zeta[:k]) == pytest.approx(0.005, rel=0.02)


def _off_resonance(freq: np.ndarray, zeta: np.ndarray, top_hz: float) -> np.ndarray:
    light = freq[zeta < LIGHTLY_DAMPED]
    grid = np.geomspace(0.5, top_hz, 40)
    keep = [np.all(np.abs(f - light) > OFF_RESONANCE * light) for f in grid]
    return grid[np.array(keep)]


@pytest.mark.parametrize(("axial", "name", "top_hz"), CASES)
def test_frfs_off_resonance_within_one_percent(cases, axial, name, top_hz) -> None:
    """Platform x, y, z and the arm angles per platform force and arm-angle reference."""
    lm, _, oracle, (freq, zeta) = cases[axial, name]
    f = _off_resonance(freq, zeta, top_hz)
    assert f.size >= 25 and f[-1] > 0.6 * top_hz  # the check spans the band, resonances out
    outputs = PLATFORM + ARMS
    ours = np.moveaxis(lm.select(INPUTS, outputs).frequency_response(f), 0, -1)
    theirs = oracle.frequency_response(f, INPUTS, outputs)
    # the platform's response vector per input: free of the zero crossings of one axis
    err = np.linalg.norm(ours[:3] - theirs[:3], axis=0) / np.linalg.norm(theirs[:3], axis=0)
    assert np.max(err) <= FRF_TOLERANCE, (np.max(err), f[np.argmax(np.max(err, axis=0))])
    for inp, out in DIRECT:
        i, o = INPUTS.index(inp), outputs.index(out)
        rel = np.abs(ours[o, i] / theirs[o, i] - 1.0)
        assert np.max(rel) <= FRF_TOLERANCE, (inp, out, np.max(rel))


@pytest.fixture(scope="module")
def other_loops(robots):
    """At p2: the velocity loops alone, and no controller (the voltages as inputs)."""
    robot, pose = robots["rigid"][0].robot, np.array(POSES["p2"])
    out = {}
    for loop in ("velocity", "open"):
        oracle = CoupledFE(robots["rigid"][1], pose, loop)
        cs = CoupledSystem(robot, loop)
        out[loop] = (coupled_linear_model(cs, pose), coupled_modes(cs, pose), oracle,
                     _oscillatory(oracle.poles()))
    return out


@pytest.mark.parametrize(("loop", "reference"), [("velocity", "speed_ref"),
                                                 ("open", "motor_voltage")])
def test_other_loops_against_the_oracle(other_loops, loop, reference) -> None:
    """``--loop velocity|open``: modes below 600 Hz and FRFs off resonance (measured 0.2 %)."""
    lm, modes, oracle, (freq, zeta) = other_loops[loop]
    k = int(np.sum(freq < MODES_BELOW_HZ))
    assert k >= 15 and int(np.sum(modes.frequencies_hz < MODES_BELOW_HZ)) == k
    np.testing.assert_allclose(modes.frequencies_hz[:k], freq[:k], rtol=3e-4)
    np.testing.assert_allclose(modes.damping_ratios[:k], zeta[:k], rtol=2e-3)
    f = _off_resonance(freq, zeta, 600.0)
    inputs = ["platform_force_x", "platform_force_z", f"{reference}_1", f"{reference}_2"]
    outputs = [*PLATFORM, "motor_speed_1", "arm_1"]
    ours = np.moveaxis(lm.select(inputs, outputs).frequency_response(f), 0, -1)
    theirs = oracle.frequency_response(f, inputs, outputs)
    err = np.linalg.norm(ours[:3] - theirs[:3], axis=0) / np.linalg.norm(theirs[:3], axis=0)
    assert np.max(err) <= FRF_TOLERANCE, np.max(err)
    rel = np.abs(ours[3:] / theirs[3:] - 1.0)
    assert np.max(rel) <= FRF_TOLERANCE, np.max(rel)


def _cli_frf(capsys, *argv) -> np.ndarray:
    status = cli_main.main(["frf", *argv, "--json"])
    out = capsys.readouterr()
    assert status == 0, out.err
    data = json.loads(out.out)
    return np.asarray(data["magnitude"]) * np.exp(1j * np.radians(data["phase_deg"]))


@pytest.fixture(scope="module")
def rotary_file(tmp_path_factory):
    """A robot file of the spec's rotary Delta."""
    path = tmp_path_factory.mktemp("rotary_fe") / "rotary.toml"
    path.write_text('[robot]\nkind = "rotary_delta"\n')
    return str(path)


def test_cli_frf_against_the_oracle(cases, rotary_file, capsys) -> None:
    """``pinflex frf`` at p2: platform z per force z and platform x per arm-1 reference."""
    _, _, oracle, (freq, zeta) = cases["rigid", "p2"]
    f = _off_resonance(freq, zeta, 600.0)[::4]
    pose = [str(v) for v in POSES["p2"]]
    for inp, out in (("platform_force_z", "platform_z"), ("position_ref_1", "platform_x")):
        ours = _cli_frf(capsys, "--config", rotary_file, "--pose", *pose, "--input", inp,
                        "--output", out, "--freqs", *map(str, f))
        theirs = oracle.frequency_response(f, [inp], [out])[0, 0]
        assert np.max(np.abs(ours / theirs - 1.0)) <= FRF_TOLERANCE, (inp, out)


def test_cli_frf_without_mechanics_is_the_lumped_load(rotary_file, capsys) -> None:
    """``--no-mechanics``: the spec's lumped servo loop with ``n^2 J_load`` at the motor."""
    spec = RotaryDeltaSpec()
    f = np.geomspace(0.5, 2000.0, 12)
    for out in ("arm_1", "motor_speed_1"):
        ours = _cli_frf(capsys, "--config", rotary_file, "--no-mechanics", "--input",
                        "position_ref_1", "--output", out, "--freqs", *map(str, f))
        theirs = lumped_response(spec, f, out)
        # the same rational function: only the JSON's printed digits differ
        np.testing.assert_allclose(ours, theirs, rtol=1e-6)
    # it is the spec's J_load: 10 % more load moves the response far beyond that
    heavier = dataclasses.replace(spec, hub_inertia=spec.hub_inertia + 0.1
                                  * spec.lumped_load_inertia)
    assert np.max(np.abs(lumped_response(heavier, f, "arm_1") / theirs - 1.0)) > 1e-2
