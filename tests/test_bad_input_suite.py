"""Bad input over every command: generated robot files and options, run in-process.

Every run must end with exit status 0 or 2 (never 1, the status of a failure
inside), never print a traceback or an "internal error", end a refusal with one
line naming the command, and, when it succeeds with ``--json``, print strict JSON
whose numbers are all finite. The cases are drawn with a fixed seed, so a failure
is reproducible; the message lists every failing case.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from pinflex.cli.main import COMMANDS, main
from pinflex.params import PLAUSIBLE_RANGES

SEED = 20261217
STRING_KEYS = {"rod.section": ("solid_circle", "tube"), "rod.axial": ("rigid", "elastic")}
LIST_KEYS = {"platform.inertia": 3, "geometry.rail_angles_deg": 3}


def _strict(text: str) -> object:
    def refuse(name: str) -> float:
        """Refuse NaN and Infinity."""
        raise ValueError(f"non-finite JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _finite(value: object) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite(v) for v in value)
    return True


def run(capsys, argv: list[str]) -> str | None:
    """Run one command line; a description of what is wrong with its outcome, or None."""
    try:
        status = main(argv)
    except BaseException as exc:  # noqa: BLE001 - any escape is a defect
        capsys.readouterr()
        return f"raised {type(exc).__name__}: {exc}"
    out, err = capsys.readouterr()
    if "Traceback" in err or "internal error" in err:
        return f"exit {status}: {err.strip()[-300:]}"
    if status not in (0, 2):
        return f"exit {status}: {err.strip()[-300:]}"
    if status == 2:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        if not last.startswith("pinflex"):
            return f"exit 2 without a pinflex message: {err!r}"
        if out:
            return f"exit 2 with standard output {out[:100]!r}"
    if status == 0 and "--json" in argv:
        try:
            data = _strict(out)
        except ValueError as exc:
            return f"exit 0 with invalid or non-strict JSON ({exc}): {out[:200]!r}"
        if not _finite(data):
            return f"exit 0 with a non-finite number in {out[:200]!r}"
    return None


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}"
    return str(value)


def robot_files(rng: np.random.Generator, count: int) -> list[tuple[str, bytes]]:
    """``count`` robot files: one or two bad (or extreme) values each, plus broken files."""
    keys = sorted(PLAUSIBLE_RANGES) + sorted(STRING_KEYS) + ["geometry.rail_angles_deg"]
    files: list[tuple[str, bytes]] = []
    broken = [
        ("bom", b"\xef\xbb\xbf[slider]\nmass = 0.4\n"),
        ("utf16", "[slider]\nmass = 0.4\n".encode("utf-16")),
        ("binary", bytes(rng.integers(0, 256, 512, dtype=np.uint8))),
        ("latin1", "[slider] # é\nmass = 0.4\n".encode("latin-1")),
        ("truncated", b"[slider]\nmass = "),
        ("unknown section", b"[gripper]\nmass = 1.0\n"),
        ("unknown key", b"[slider]\nmas = 0.4\n"),
        ("duplicate key", b"[slider]\nmass = 0.4\nmass = 0.5\n"),
        ("top-level key", b"mass = 0.4\n"),
        ("sub-table", b"[slider.extra]\nmass = 0.4\n"),
        ("section not a table", b"slider = 3\n"),
        ("tube without diameters", b'[rod]\nsection = "tube"\n'),
        ("tube inner >= outer", b'[rod]\nsection = "tube"\nouter_diameter = 0.004\n'
                                b"inner_diameter = 0.004\n"),
        ("rod at the singular length", b"[geometry]\nrod_length = 0.16000000001\n"),
    ]
    files.extend(broken)
    while len(files) < count:
        lines: dict[str, list[str]] = {}
        for _ in range(int(rng.integers(1, 3))):
            key = keys[int(rng.integers(len(keys)))]
            section, name = key.split(".")
            if key in STRING_KEYS:
                pool: list[object] = [*STRING_KEYS[key], "beam", "", 3, 1.5, True]
            else:
                lo, hi, _ = PLAUSIBLE_RANGES.get(key, (1.0, 1.0, ""))
                pool = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -1.0, 0.0,
                        "x", True, [1.0, 2.0], {}, 10.0 * hi + 1.0, lo / 10.0, 2.5, -3,
                        10**6]
            value = pool[int(rng.integers(len(pool)))]
            if key in LIST_KEYS and not isinstance(value, (list, dict, str, bool)):
                size = int(rng.choice([2, 3, 4]))
                value = [value] * size if key != "geometry.rail_angles_deg" else [
                    value, 210.0, 330.0][:size]
            lines.setdefault(section, []).append(f"{name} = {_toml(value)}")
        text = "".join(f"[{s}]\n" + "\n".join(v) + "\n" for s, v in lines.items())
        files.append((text.strip().replace("\n", " | "), text.encode()))
    return files


# the commands that read a robot file, with the cheapest valid remaining arguments
def _commands(tmp: Path) -> dict[str, list[str]]:
    return {
        "ik": ["ik", "--pose", "0", "0", "0", "--json"],
        "statics": ["statics", "--pose", "0", "0", "0", "--json"],
        "urdf": ["urdf", "--out", str(tmp / "r.urdf"), "--json"],
        "modes": ["modes", "--pose", "0", "0", "0", "--count", "3", "--json"],
        "frf": ["frf", "--no-mechanics", "--input", "position_ref_1", "--output", "slider_1",
                "--freqs", "10", "--json"],
        "map": ["map", "--grid", "1", "1", "1", "--workers", "1", "--no-progress",
                "--no-figure", "--out", str(tmp / "m.parquet"), "--json"],
    }


def test_generated_robot_files_are_refused_or_computed_cleanly(tmp_path, capsys):
    """Generated robot files are refused or computed cleanly."""
    rng = np.random.default_rng(SEED)
    files = robot_files(rng, 220)
    commands = _commands(tmp_path)
    names = sorted(commands)
    failures = []
    for n, (label, content) in enumerate(files):
        robot = tmp_path / f"robot{n}.toml"
        robot.write_bytes(content)
        name = names[n % len(names)] if n >= 14 else "ik"
        argv = [*commands[name], "--config", str(robot)]
        problem = run(capsys, argv)
        if problem:
            failures.append(f"{name} with [{label}]: {problem}")
        for leftover in (tmp_path / "m.parquet", tmp_path / "r.urdf"):
            leftover.unlink(missing_ok=True)
    assert len(files) >= 200
    assert not failures, f"{len(failures)} of {len(files)} cases:\n" + "\n".join(failures)


def _bad_options(tmp: Path, rng: np.random.Generator) -> list[list[str]]:
    """Bad option values for every command."""
    folder = tmp / "a folder"
    folder.mkdir(exist_ok=True)
    fifo = tmp / "fifo"
    if not fifo.exists():
        os.mkfifo(fifo)
    bad_numbers = ["nan", "inf", "-inf", "-1", "0", "1e400", "abc", "1e-320", "1e12", "-1e-3"]
    bad_paths = [str(folder), str(fifo), str(tmp / "missing" / "x.out"), "", "/dev/null"]
    cases: list[list[str]] = []
    pose = ["--pose", "0", "0", "0"]
    templates = [
        ["ik", "--pose", "{n}", "0", "0"],
        ["fk", "--sliders", "{n}", "0.14", "0.14"],
        ["statics", "--pose", "0", "{n}", "0"],
        ["modes", *pose, "--count", "{n}"],
        ["modes", *pose, "--coupled", "--loop", "{w}"],
        ["frf", "--no-mechanics", "--input", "position_ref_1", "--output", "slider_1",
         "--freqs", "{n}"],
        ["frf", "--no-mechanics", "--input", "{w}", "--output", "slider_1", "--freqs", "1"],
        ["frf", "--no-mechanics", "--input", "position_ref_1", "--output", "slider_1",
         "--logspace", "1", "100", "{n}"],
        ["frf", "--no-mechanics", "--input", "position_ref_1", "--output", "slider_1",
         "--freqs", "1", "--plot", "{p}"],
        ["urdf", "--out", "{p}"],
        ["codegen", "--out", "{p}"],
        ["codegen", "--out", str(tmp / "code"), "--name", "{w}"],
        ["codegen", "--out", str(tmp / "code"), "--actuator", "{w}"],
        ["simulate", "--trajectory", "step", "--duration", "{n}", "--out", str(tmp / "s.npz")],
        ["simulate", "--trajectory", "step", "--sample-rate", "{n}", "--out",
         str(tmp / "s.npz")],
        ["simulate", "--trajectory", "step", "--rtol", "{n}", "--out", str(tmp / "s.npz")],
        ["simulate", "--trajectory", "{w}", "--out", str(tmp / "s.npz")],
        ["simulate", "--trajectory", "step", "--out", "{p}"],
        ["simulate", "--trajectory", "step", "--force-pulse", "0", "{n}", "0", "0", "1",
         "--out", str(tmp / "s.npz")],
        ["map", "--grid", "{n}", "1", "1", "--out", str(tmp / "m.parquet")],
        ["map", "--grid", "1", "1", "1", "--workers", "{n}", "--out", str(tmp / "m.parquet")],
        ["map", "--grid", "1", "1", "1", "--margin", "{n}", "--out", str(tmp / "m.parquet")],
        ["map", "--grid", "1", "1", "1", "--out", "{p}"],
        ["map", "--grid", "1", "1", "1", "--scheduler", "{w}", "--out", str(tmp / "m.parquet")],
        ["sweep", "--set", "slider.mass", "{n}", "--out", str(tmp / "s.parquet")],
        ["sweep", "--set", "{w}", "1", "--out", str(tmp / "s.parquet")],
        ["montecarlo", "--dist", "slider.mass", "normal", "0.4", "{n}", "--draws", "2",
         "--out", str(tmp / "mc.parquet")],
        ["montecarlo", "--dist", "slider.mass", "{w}", "0.4", "0.01", "--draws", "2",
         "--out", str(tmp / "mc.parquet")],
        ["montecarlo", "--dist", "slider.mass", "normal", "0.4", "0.01", "--draws", "{n}",
         "--out", str(tmp / "mc.parquet")],
        ["calibrate", "--target-hz", "{n}", "--free", "drive.transmission", "--out",
         str(tmp / "c.toml")],
        ["calibrate", "--target-hz", "229", "--free", "{w}", "--out", str(tmp / "c.toml")],
        ["calibrate", "--target-hz", "229", "--free", "drive.transmission", "--out", "{p}"],
        ["tune", "--out", str(tmp / "t.toml"), "--worst", "{n}"],
        ["tune", "--out", str(tmp / "t.toml"), "--min-damping", "{n}", "--worst", "0"],
        ["tune", "--out", "{p}", "--worst", "0"],
        ["report", "--out", "{p}"],
        ["report", "--out", str(tmp / "rep"), "--resolution", "{w}"],
        ["view", "--html", "{p}"],
        ["view", "--mode", "{n}", "--html", str(tmp / "v.html")],
        ["view", "--sim", "{p}", "--html", str(tmp / "v.html")],
        ["shape", "--move-only", "--no-verify", "--effector-masses", "--duration", "{n}"],
        ["plan", "--intervals", "{n}"],
        ["plan", "--solver", "{w}"],
        ["plan", "--cycle", "--dwell-place", "{n}", "--intervals", "2"],
        ["plan", "--cycle", "--dwell-pick", "{n}", "--intervals", "2"],
        ["plan", "--cycle", "--lift", "{n}", "--intervals", "2"],
        ["plan", "--cycle", "--pick", "{n}", "0", "0", "--place", "0.03", "0", "0",
         "--intervals", "2"],
        ["plan", "--cycle", "--start", "{n}", "0", "0"],
        ["plan", "--pick", "{n}", "0", "0", "--place", "0.03", "0", "0"],
        ["shape", "--move-only", "--no-verify", "--effector-masses", "--tolerance", "{n}",
         "--target", "0.03", "{n}", "0"],
        ["shape", "--no-verify", "--effector-masses", "--workspace-grid", "1", "1", "1",
         "--bounds", "-0.01", "{n}", "0", "0", "0", "0"],
    ]
    words = ["bogus", "", "-", "--json", "x;rm -rf /", "ftp://h:1", "1", "a__b", "nan"]
    for template in templates:
        for _ in range(3):
            case = [a.replace("{n}", bad_numbers[int(rng.integers(len(bad_numbers)))])
                     .replace("{w}", words[int(rng.integers(len(words)))])
                     .replace("{p}", bad_paths[int(rng.integers(len(bad_paths)))])
                    for a in template]
            cases.append(case)
    return cases


def test_generated_bad_options_of_every_command_exit_2_cleanly(tmp_path, capsys):
    """Generated bad options of every command exit 2 cleanly."""
    rng = np.random.default_rng(SEED + 1)
    cases = _bad_options(tmp_path, rng)
    covered = {case[0] for case in cases}
    assert covered >= {"ik", "fk", "statics", "modes", "frf", "urdf", "codegen", "simulate",
                       "map", "sweep", "montecarlo", "calibrate", "tune", "report", "view",
                       "shape", "plan"}
    assert covered >= set(COMMANDS) - {"config"}  # config computes nothing: --config only
    failures = []
    for argv in cases:
        problem = run(capsys, argv)
        if problem:
            failures.append(f"{' '.join(repr(a) if ' ' in a or not a else a for a in argv)}: "
                            f"{problem}")
    assert len(cases) >= 100
    assert not failures, f"{len(failures)} of {len(cases)} cases:\n" + "\n".join(failures)


@pytest.mark.parametrize("argv", [["--help"], ["map", "--help"], []])
def test_help_and_no_command_do_not_raise(argv, capsys):
    """Help and no command do not raise."""
    assert main(argv) in (0, 2)
    capsys.readouterr()
