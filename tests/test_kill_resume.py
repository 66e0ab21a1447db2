"""Signals: a map killed at random points (SIGKILL, SIGTERM) resumes to the same bits, no orphan.

Each run is a real ``pinflex map`` process (forked from a driver that imported
pinflex and the map command once) with its own fork server and two pool workers (rigid rods and
one-point chunks: a part file every few milliseconds). Only the main process is
signalled, the hard case: its fork server, resource tracker and workers must end
by themselves.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from sweep_helpers import assert_tables_identical

REPO = Path(__file__).resolve().parents[1]
KILLS = 10
ORPHAN_TIMEOUT_S = 15.0


def _ppid_and_state(pid: int) -> tuple[int, str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return int(fields[1]), fields[0]


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            info = _ppid_and_state(int(entry))
            if info is not None:
                children.setdefault(info[0], []).append(int(entry))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def alive(pid: int) -> bool:
    """Whether the process runs (a zombie has ended)."""
    info = _ppid_and_state(pid)
    return info is not None and info[1] not in ("Z", "X")


DRIVER = """
import os, sys
from pinflex.cli.main import main
# what every run of the map command imports (each run would import it again, ~3 s on two
# loaded cores, twelve times): the runs still start their own fork server and workers
import pinflex.cli.map, pinflex.sweep.workspace_map, pyarrow.compute
for line in sys.stdin:
    err, *argv = line.split()
    pid = os.fork()
    if pid == 0:  # a fresh run, with pinflex already imported: no interpreter start-up
        fd = os.open(err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(fd, 2)
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
        os._exit(main(argv))
    print("pid", pid, flush=True)
    print("rc", os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""
"""Runs ``pinflex`` commands on request, each in a child forked from one interpreter that
imported pinflex and the map command once (each run still starts its own fork server and
workers)."""


class Driver:
    """The test's handle on :data:`DRIVER`."""

    def __init__(self, robot: Path, tmp: Path) -> None:
        env = {**os.environ,
               "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
        self.proc = subprocess.Popen([sys.executable, "-c", DRIVER], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env)
        self.robot, self.tmp, self.runs = robot, tmp, 0

    def start(self, out: Path) -> tuple[int, Path]:
        """Start a map to ``out``; its pid and its stderr file."""
        self.runs += 1
        err = self.tmp / f"err{self.runs}.txt"
        argv = ["map", "--config", str(self.robot), "--grid", "6", "6", "3", "--workers", "2",
                "--chunk-size", "1", "--no-progress", "--no-figure", "--out", str(out)]
        self.proc.stdin.write(" ".join([str(err), *argv]) + "\n")
        self.proc.stdin.flush()
        word, pid = self.proc.stdout.readline().split()
        assert word == "pid"
        return int(pid), err

    def status(self) -> int:
        """The exit status of the last run (a negative signal number if killed)."""
        word, rc = self.proc.stdout.readline().split()
        assert word == "rc"
        return int(rc)

    def close(self) -> None:
        """End the driver."""
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def test_killed_and_resumed_map_is_bit_identical_without_orphans(tmp_path):
    """Killed and resumed map is bit identical without orphans."""
    robot = tmp_path / "rigid.toml"
    robot.write_text("[rod]\nmodes_per_plane = 0\n")
    driver = Driver(robot, tmp_path)
    reference = tmp_path / "reference.parquet"
    _, err = driver.start(reference)
    assert driver.status() == 0, err.read_text()

    out = tmp_path / "killed.parquet"
    parts = out.with_name(out.name + ".parts")
    rng = np.random.default_rng(14)
    kills = {signal.SIGKILL: 0, signal.SIGTERM: 0}
    attempts = 0
    while sum(kills.values()) < KILLS:
        attempts += 1
        assert attempts < 3 * KILLS, "the map finished before it could be killed"
        sig = signal.SIGKILL if sum(kills.values()) % 2 == 0 else signal.SIGTERM
        before = set(parts.glob("part-*.parquet")) if parts.is_dir() else set()
        pid, err = driver.start(out)
        deadline = time.monotonic() + 120
        # wait until this run computes (a new part), then a random point of the computation
        while alive(pid) and not (parts.is_dir() and set(parts.glob("part-*.parquet")) - before):
            assert time.monotonic() < deadline
            time.sleep(0.005)
        time.sleep(float(rng.uniform(0.0, 0.15)))
        family = descendants(pid)
        if not alive(pid):  # finished first: start again on a fresh output
            assert driver.status() == 0
            out.unlink()
            continue
        os.kill(pid, sig)
        status = driver.status()
        if sig == signal.SIGTERM:
            assert status == 143, err.read_text()
            text = err.read_text()
            assert "interrupted; the points done are kept" in text and "Traceback" not in text
        else:
            assert status == -signal.SIGKILL
        kills[sig] += 1
        deadline = time.monotonic() + ORPHAN_TIMEOUT_S
        while any(alive(p) for p in family) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = [p for p in family if alive(p)]
        assert not left, f"orphans after {sig.name}: {left}"
    assert kills[signal.SIGKILL] >= 5 and kills[signal.SIGTERM] >= 5
    done_before = len(list(parts.glob("part-*.parquet")))
    _, err = driver.start(out)
    assert driver.status() == 0, err.read_text()
    driver.close()
    assert done_before > 0  # the final run resumed what the killed runs stored
    assert_tables_identical(pq.read_table(out), pq.read_table(reference))
    assert pq.read_schema(out).metadata == pq.read_schema(reference).metadata
    assert not parts.exists()


def test_sigterm_ends_any_command_like_ctrl_c(monkeypatch, capsys):
    """SIGTERM in the middle of a command: one line, exit 143, the handler restored after."""
    from pinflex.cli import main

    def slow(args):
        """A command that receives SIGTERM while it works."""
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5.0)  # interrupted by the handler's KeyboardInterrupt
        raise AssertionError("SIGTERM did not stop the command")

    before = signal.getsignal(signal.SIGTERM)
    parser = main.build_parser("ik")
    sub = next(a for a in parser._actions if a.dest == "command")
    sub.choices["ik"].set_defaults(func=slow)
    monkeypatch.setattr(main, "build_parser", lambda command=None: parser)
    assert main.main(["ik", "--pose", "0", "0", "0"]) == 143
    assert capsys.readouterr().err == "pinflex ik: terminated\n"
    assert signal.getsignal(signal.SIGTERM) == before
