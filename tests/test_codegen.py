"""Generated C of the drive and controller: compiles, and agrees with the Python evaluation."""

from __future__ import annotations

import json
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest
from cli_helpers import rotary_and_urdf

from pinflex.cli import main as cli_main
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters
from pinflex.servo.codegen import generate_servo_code, servo_functions
from pinflex.servo.control import Series, VelocityPI

C_REL = 1e-12
"""Compiled C vs CasADi's virtual machine [relative]: the same operations, both in double
(gcc -O2 keeps IEEE semantics; differences are a few ulp from libm)."""

GCC = shutil.which("gcc")

SCALES = {"x": np.array([20.0, 5.0, 400.0, 0.05]), "z": np.array([0.05]),
          "position_ref": 0.1, "slider_position": 0.1, "motor_speed": 400.0,
          "voltage": 250.0, "load_torque": 2.0}


def _compile(tmp_path, saturation):
    source, header = generate_servo_code(DeltaParameters(), tmp_path / "gen",
                                         saturation=saturation)
    lib = tmp_path / f"libservo_{saturation}.so"
    subprocess.run([GCC, "-O2", "-shared", "-fPIC", str(source), "-o", str(lib), "-lm"],
                   check=True, capture_output=True, timeout=60)
    return source, header, lib


def _random_args(f, rng, n):
    args = []
    for k in range(f.n_in()):
        name, size = f.name_in(k), f.numel_in(k)
        scale = np.resize(np.asarray(SCALES[name], dtype=float), size)
        args.append(rng.uniform(-1.0, 1.0, size=(size, n)) * scale[:, None])
    return args


@pytest.mark.skipif(GCC is None, reason="no C compiler")
@pytest.mark.parametrize("saturation", ["hard", "smooth"])
def test_generated_c_compiles_and_agrees(tmp_path, saturation):
    """The generated C compiles and equals the CasADi functions at 500 random points to C_REL."""
    source, header, lib = _compile(tmp_path, saturation)
    rng = np.random.default_rng(7)
    worst = 0.0
    for f in servo_functions(DeltaParameters(), saturation):
        compiled = ca.external(f.name(), str(lib))
        args = _random_args(f, rng, 500)
        want = f.map(500)(*args)
        got = compiled.map(500)(*args)
        want = want if isinstance(want, (list, tuple)) else [want]
        got = got if isinstance(got, (list, tuple)) else [got]
        for a, b in zip(want, got, strict=True):
            a, b = a.full(), b.full()
            err = np.abs(a - b) / np.maximum(np.abs(a), 1e-300)
            worst = max(worst, float(err[np.abs(a) > 0].max(initial=0.0)))
            assert np.array_equal(a == 0.0, b == 0.0)
    assert worst < C_REL
    text = header.read_text()
    assert "pinflex_servo_controller  arg: z[1]" in text
    assert "kpp = 10000 (rad/s)/m" in text
    assert f"saturated, {saturation}" in text


def test_functions_evaluate_the_python_model():
    """The controller and drive functions give the hand-computed cascade and gear force."""
    p = DeltaParameters()
    ctrl, drive, lumped = servo_functions(p, "hard")
    zdot, u = ctrl([0.001], 0.0101, 0.01, 0.5)
    e = p.control.kpp * 0.0001 - 0.5
    assert float(zdot) == pytest.approx(e, rel=1e-12)
    assert float(u) == pytest.approx(p.control.kpv * (e + 0.001 / p.control.tiv), rel=1e-12)
    assert float(ctrl([0.0], 1.0, 0.0, 0.0)[1]) == p.drive.supply_voltage
    xdot, force = drive([0.0, 1.0, 0.0], 0.0, 0.0)
    d = p.drive
    assert float(force) == pytest.approx(d.gear_stiffness * d.gear_ratio / d.transmission,
                                         rel=1e-14)
    assert [lumped.name_out(k) for k in range(4)] == ["xdot", "motor_speed",
                                                      "slider_position", "voltage"]


def test_codegen_command(tmp_path, capsys):
    """`pinflex codegen` writes the .c and .h files; a file as --out exits 2."""
    out = tmp_path / "c"
    assert cli_main.main(["codegen", "--out", str(out), "--name", "servo_a", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["functions"] == ["servo_a_controller", "servo_a_drive", "servo_a_lumped"]
    assert sorted(p.name for p in out.iterdir()) == ["servo_a.c", "servo_a.h"]
    assert "servo_a_controller" in (out / "servo_a.c").read_text()
    target = tmp_path / "file"
    target.write_text("x")
    assert cli_main.main(["codegen", "--out", str(target)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err


def test_errors_name_the_problem(tmp_path):
    """Bad C names, controllers and saturation kinds are refused."""
    p = DeltaParameters()
    with pytest.raises(ConfigError, match="name = '9lives': must be a C identifier"):
        generate_servo_code(p, tmp_path, name="9lives")
    with pytest.raises(ConfigError, match="the controller for code generation must take"):
        servo_functions(p, controller=Series(VelocityPI(1.0, 0.1)))
    with pytest.raises(ConfigError, match="saturation = 'soft'"):
        servo_functions(p, saturation="soft")


def test_codegen_on_a_urdf_robot_equals_its_kind(tmp_path, capsys):
    """`pinflex codegen` on the rotary Delta's URDF (``[robot] urdf``) equals the kind's chain.

    Its controller and drive equal the kind's at random inputs to 1e-15 (the constants
    reach it through the extension alone, the file's override applied); its lumped loop
    has the rotor alone (no lumped load); ``--actuator`` picks a chain, and an unknown
    actuator exits 2 listing the actuators.
    """
    import numpy as np

    from pinflex.params_rotary import RotaryDeltaParameters
    from pinflex.robot_file import load_robot_file
    from pinflex.robots import build_robot
    from pinflex.servo.codegen import ChainServo
    from pinflex.servo.drives import ServoDrive

    kind, generic = rotary_and_urdf(tmp_path, "[control]\nkpp = 3000.0\n",
                                    "[control]\nkpv = 1.5\n")
    capsys.readouterr()
    assert cli_main.main(["codegen", "--config", str(generic), "--out", str(tmp_path / "c"),
                          "--actuator", "drive_2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["functions"][0] == "pinflex_servo_controller"
    header = (tmp_path / "c" / "pinflex_servo.h").read_text()
    assert "kpp = 3000 (rad/s)/rad, kpv = 1.5 V/(rad/s)" in header

    params = RotaryDeltaParameters().with_values(**{"control.kpp": 3000.0, "control.kpv": 1.5})
    robot = build_robot(load_robot_file(generic))
    assert robot.lumped_load_inertia is None
    chain = ChainServo.of_actuator(robot.robot.actuated[1], robot.lumped_load_inertia)
    assert chain.revolute and chain.member == "joint"
    ours, theirs = servo_functions(chain), servo_functions(params)
    rng = np.random.default_rng(7)
    for k in range(2):  # controller and drive: the kind's, to round-off
        args = [rng.normal(size=ours[k].size_in(i)) for i in range(ours[k].n_in())]
        for a, b in zip(ours[k].call(args), theirs[k].call(args), strict=True):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-15, atol=0.0)
    lumped = ServoDrive(chain.drive.drive, 0.0)  # the rotor alone
    x = rng.normal(size=3)
    out = ours[2](np.r_[x, 0.0], 0.0, 0.0)
    voltage = float(out[3])
    assert voltage != 0.0  # the cascade acts at a random state
    expected = lumped.lumped_state_derivative(x, voltage).full().ravel()
    np.testing.assert_allclose(out[0].full().ravel()[:3], expected, rtol=1e-14)
    assert cli_main.main(["codegen", "--config", str(generic), "--out", str(tmp_path / "d"),
                          "--actuator", "drive_9"]) == 2
    assert "unknown actuator 'drive_9'; the actuators are drive_1, drive_2, drive_3" in (
        capsys.readouterr().err)
