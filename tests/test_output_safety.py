"""Results never mix or vanish: output checks, atomic durable writes, locks, foreign parts."""

from __future__ import annotations

import concurrent.futures as cf
import os
import stat
import subprocess
import sys
from dataclasses import dataclass

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pinflex import fileio
from pinflex.cli.main import main
from pinflex.exceptions import ConfigError
from pinflex.fileio import (
    atomic_write_bytes,
    check_output_paths,
    output_lock,
    remove_stale_temporaries,
)
from pinflex.params import DeltaParameters
from pinflex.sweep.engine import RunOptions, Task, run_sweep
from pinflex.sweep.store import parts_dir

ROBOT = DeltaParameters().to_toml()
OTHER_ROBOT = DeltaParameters().with_values(**{"slider.mass": 0.5}).to_toml()


@dataclass(frozen=True)
class SumEvaluator:
    """A cheap evaluator: the sum of the pose's coordinates and the slider mass."""

    def fields(self) -> list[pa.Field]:
        """One float column."""
        return [pa.field("value", pa.float64())]

    def build(self, params):
        """The slider mass [kg]."""
        return params.slider.mass

    def evaluate(self, context, pose):
        """The pose sum plus the slider mass."""
        return {"value": float(sum(pose)) + context}


def toy_tasks(robot: str = ROBOT, n: int = 6) -> list[Task]:
    """Tasks of one robot along x."""
    return [Task(i, robot, (0.001 * i, 0.0, 0.0)) for i in range(n)]


def run_toy(out, robot: str = ROBOT):
    """The toy sweep into ``out``, on one thread."""
    with cf.ThreadPoolExecutor(1) as ex:
        return run_sweep(toy_tasks(robot), SumEvaluator(), RunOptions(out, ex, chunk_size=2))


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    """Run the command line in-process: (status, stdout, stderr)."""
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


# ------------------------------------------------------------------ check_output_paths
def test_special_files_and_folders_are_refused(tmp_path):
    """Special files and folders are refused."""
    target = tmp_path / "target.txt"
    target.write_text("keep")
    link = tmp_path / "link.urdf"
    link.symlink_to(target)
    fifo = tmp_path / "fifo.urdf"
    os.mkfifo(fifo)
    cases = {"a symbolic link": link, "a FIFO": fifo, "a device": "/dev/null",
             "is a directory": tmp_path}
    for words, path in cases.items():
        with pytest.raises(ConfigError, match=words):
            check_output_paths({"--out": path})
    with pytest.raises(ConfigError, match="must name a file"):
        check_output_paths({"--out": ""})
    with pytest.raises(ConfigError, match="does not exist"):
        check_output_paths({"--out": tmp_path / "missing" / "x.urdf"})
    with pytest.raises(ConfigError, match="exists and is not a directory"):
        check_output_paths({"--out": target}, directories=("--out",))
    assert target.read_text() == "keep" and link.is_symlink()
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_an_output_may_not_be_another_output_or_an_input(tmp_path):
    """An output may not be another output or an input."""
    robot = tmp_path / "robot.toml"
    robot.write_text("")
    with pytest.raises(ConfigError, match="--out and --figure name the same file"):
        check_output_paths({"--out": tmp_path / "a.png", "--figure": tmp_path / "a.png"})
    with pytest.raises(ConfigError, match="is the input --config"):
        check_output_paths({"--out": robot}, {"--config": str(robot)})
    alias = tmp_path / "alias.toml"
    alias.symlink_to(robot)
    with pytest.raises(ConfigError, match="is the input --config"):
        check_output_paths({"--out": robot}, {"--config": str(alias)})
    ok = check_output_paths({"--out": tmp_path / "b.urdf"}, {"--config": str(robot)})
    assert ok == {"--out": tmp_path / "b.urdf"}


@pytest.mark.parametrize("argv", [
    ["urdf", "--out", "{link}"],
    ["urdf", "--out", "{fifo}"],
    ["urdf", "--out", "{dir}"],
    ["urdf", "--out", "{dir}/missing/robot.urdf"],
    ["urdf", "--config", "{robot}", "--out", "{robot}"],
    ["map", "--grid", "2", "1", "1", "--out", "{dir}/m.png", "--workers", "1"],
    ["map", "--grid", "2", "1", "1", "--out", "{dir}/m.parquet", "--figure", "{dir}/m.parquet"],
    ["sweep", "--set", "slider.mass", "0.3", "--out", "{link}"],
    ["simulate", "--trajectory", "step", "--out", "{dir}"],
    ["calibrate", "--target-hz", "10", "--free", "drive.transmission", "--out", "{dir}"],
    ["tune", "--out", "{robot}", "--config", "{robot}"],
    ["frf", "--input", "motor_voltage_1", "--output", "motor_speed_1", "--freqs", "1",
     "--plot", "{fifo}"],
    ["codegen", "--out", "{robot}"],
    ["report", "--out", "{dir}/missing/report"],
    ["view", "--html", "{dir}"],
])
def test_every_command_refuses_a_bad_output_before_computing(argv, tmp_path, capsys,
                                                             monkeypatch):
    """Every command refuses a bad output before computing."""
    target = tmp_path / "target.txt"
    target.write_text("keep")
    (tmp_path / "link").symlink_to(target)
    os.mkfifo(tmp_path / "fifo")
    robot = tmp_path / "robot.toml"
    robot.write_text("")
    names = {"link": tmp_path / "link", "fifo": tmp_path / "fifo", "dir": tmp_path,
             "robot": robot}

    def no_computation(*args, **kwargs):  # the robot is never loaded: refused before
        """No computation."""
        raise AssertionError("the command computed before checking its outputs")

    monkeypatch.setattr("pinflex.robot_file.load_robot_file", no_computation)
    status, out, err = cli(capsys, *(a.format(**names) for a in argv))
    assert status == 2, err
    assert out == "" and len(err.strip().splitlines()) == 1, err
    assert target.read_text() == "keep" and robot.read_text() == ""
    assert (tmp_path / "link").is_symlink()


# ------------------------------------------------------------------ atomic writes
def test_atomic_write_fsyncs_without_touching_the_umask(tmp_path, monkeypatch):
    """Atomic write fsyncs without touching the umask."""
    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: synced.append(fd) or real_fsync(fd))

    def no_umask(mask):
        """No umask."""
        raise AssertionError("the process umask must not be changed")

    monkeypatch.setattr(os, "umask", no_umask)
    path = atomic_write_bytes(tmp_path / "a.bin", b"data")
    assert path.read_bytes() == b"data" and len(synced) >= 2  # the file, then its folder
    monkeypatch.undo()
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o666 & ~mask
    for special in (tmp_path / "dir",):
        special.mkdir()
        with pytest.raises(ConfigError, match="directory"):
            atomic_write_bytes(special, b"x")


def test_stale_temporaries_of_dead_processes_are_removed(tmp_path):
    """Stale temporaries of dead processes are removed."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    target = tmp_path / "r.urdf"
    stale = tmp_path / f".r.urdf.{dead_pid}.0badcafe.tmp"
    live = tmp_path / f".r.urdf.{os.getppid()}.0badcafe.tmp"
    other = tmp_path / f".other.{dead_pid}.0badcafe.tmp"
    for f in (stale, live, other):
        f.write_bytes(b"half")
    atomic_write_bytes(target, b"whole")
    assert not stale.exists() and live.exists() and other.exists()
    assert remove_stale_temporaries(tmp_path / "other") == [other]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, live.name])


# ------------------------------------------------------------------ sweeps
def test_a_foreign_part_is_refused_not_adopted(tmp_path):
    """A part of another robot's sweep in a manifest-less folder must not be mixed in."""
    other = tmp_path / "other.parquet"
    run_toy(other, OTHER_ROBOT)
    foreign = pq.read_table(other).slice(0, 2)  # ids 0, 1 of another robot, its fingerprint
    out = tmp_path / "out.parquet"
    parts = parts_dir(out)
    parts.mkdir()
    pq.write_table(foreign, parts / "part-000000000-000000001.parquet")
    with pytest.raises(ConfigError, match="belongs to a different sweep"):
        run_toy(out)
    assert not out.exists()
    (parts / "part-000000000-000000001.parquet").unlink()
    (parts / "manifest.json").write_text("{not json")
    with pytest.raises(ConfigError, match="corrupt"):
        run_toy(out)
    (parts / "manifest.json").unlink()
    res = run_toy(out)
    assert res.table["value"].to_pylist() == pytest.approx(
        [0.001 * i + DeltaParameters().slider.mass for i in range(6)], rel=0, abs=1e-15)


def test_a_second_run_to_a_locked_output_is_refused_naming_the_pid(tmp_path):
    """A second run to a locked output is refused naming the pid."""
    out = tmp_path / "out.parquet"
    with output_lock(out):
        with pytest.raises(ConfigError, match=f"another pinflex process \\(pid {os.getpid()}\\)"):
            run_toy(out)
        assert not parts_dir(out).exists()  # nothing was touched
    assert not fileio.lock_path(out).exists()
    assert run_toy(out).computed == 6 and not fileio.lock_path(out).exists()


def test_the_lock_excludes_another_process(tmp_path):
    """The lock excludes another process."""
    out = tmp_path / "out.parquet"
    code = ("import sys, time; from pinflex.fileio import output_lock\n"
            "with output_lock(sys.argv[1]):\n    print('locked', flush=True); time.sleep(30)\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    holder = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                              text=True, env=env)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ConfigError, match=f"pid {holder.pid}\\b"):
            run_toy(out)
    finally:
        holder.kill()
        holder.wait()
    assert run_toy(out).computed == 6  # the dead holder's lock is gone with it
