"""Compiled code is trusted only when it is ours: folder owner and mode, file digest, no shell."""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pinflex.coupled import compile_cache, fixed_step
from pinflex.coupled.system import CoupledSystem
from pinflex.params import DeltaParameters

PLANTED = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen(getenv("PINFLEX_PLANTED_MARKER"), "w");
    if (f) { fputs("PLANTED_CODE_RAN", f); fclose(f); }
}
"""


@pytest.fixture()
def private_state(monkeypatch):
    """A fresh set of per-process folders (the module keeps one per process)."""
    monkeypatch.setattr(compile_cache, "_PRIVATE", {})


def test_a_folder_others_can_write_is_not_used(tmp_path, monkeypatch, caplog, private_state):
    """A folder others can write is not used."""
    shared = tmp_path / "shared cache"
    shared.mkdir(mode=0o700)
    monkeypatch.setenv("PINFLEX_CACHE", str(shared))
    assert compile_cache.trusted_cache() == shared
    shared.chmod(0o1777)
    with caplog.at_level(logging.WARNING, logger="pinflex.coupled.compile_cache"):
        folder = compile_cache.trusted_cache()
    assert folder != shared and "others may write to it (mode 1777)" in caplog.text
    assert compile_cache.untrusted_reason(folder) is None
    assert os.stat(folder).st_mode & 0o777 == 0o700
    link = tmp_path / "link"
    link.symlink_to(shared)
    assert compile_cache.untrusted_reason(link) == "it is a symbolic link"
    fresh = tmp_path / "new" / "cache"
    monkeypatch.setenv("PINFLEX_CACHE", str(fresh))
    assert compile_cache.trusted_cache() == fresh and os.stat(fresh).st_mode & 0o777 == 0o700


def test_a_library_loads_only_with_its_own_digest(tmp_path, caplog):
    """A library loads only with its own digest."""
    lib = tmp_path / "lib.so"
    lib.write_bytes(b"\x7fELF built here")
    lib.chmod(0o700)
    assert not compile_cache.verified(lib)  # no digest: not built by pinflex
    compile_cache.record(lib)
    assert compile_cache.verified(lib)
    assert os.stat(compile_cache.digest_path(lib)).st_mode & 0o777 == 0o600
    lib.write_bytes(b"\x7fELF planted")
    with caplog.at_level(logging.WARNING):
        assert not compile_cache.verified(lib)
    assert "does not match the digest" in caplog.text
    compile_cache.record(lib)
    lib.chmod(0o722)
    assert not compile_cache.verified(lib)


def test_the_build_folder_a_shell_sees_has_safe_characters(monkeypatch, private_state, tmp_path):
    """The build folder a shell sees has safe characters."""
    odd = tmp_path / "a;touch INJECTED;b c"
    odd.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(odd))
    folder = compile_cache.build_folder()
    assert compile_cache.SHELL_SAFE.match(str(folder)) and folder.is_dir()
    assert not str(folder).startswith(str(odd))


def test_a_planted_library_never_runs_and_odd_cache_paths_work(tmp_path, monkeypatch, caplog):
    """A planted library never runs, and a cache path with a space and a ';' works.

    The RK4 chunk is compiled into such a path; then a library whose constructor
    writes a marker is planted under its name: pinflex rebuilds instead of loading.
    """
    compiler = shutil.which("gcc") or shutil.which("cc")
    assert compiler is not None, "the RK4 --jit path needs a C compiler"
    cache = tmp_path / "my cache;dir"
    cache.mkdir(mode=0o700)
    cs = CoupledSystem(DeltaParameters().with_values(**{"rod.modes_per_plane": 0}), "position")
    chunk = fixed_step.rk4_chunk(cs, 2e-4, 3, 2, True, cache)
    interpreted = fixed_step.rk4_chunk(cs, 2e-4, 3, 2, False, cache)
    op = cs.operating_point(np.zeros(3))
    coefficients = np.zeros((4 * cs.n_inputs, 3))
    coefficients[:cs.n_inputs, :] = op.u[:, None]
    inputs = np.tile(op.u[:, None], (1, 3))
    expected = np.array(interpreted(op.x, coefficients, inputs)[0])
    # no fused multiply-adds: the C code rounds as the virtual machine does, to the bit
    np.testing.assert_array_equal(np.array(chunk(op.x, coefficients, inputs)[0]), expected)
    (built,) = cache.glob("rk4_chunk_*.so")
    good = built.read_bytes()
    source = tmp_path / "planted.c"
    source.write_text(PLANTED)
    marker = tmp_path / "marker.txt"
    monkeypatch.setenv("PINFLEX_PLANTED_MARKER", str(marker))

    def plant(folder: Path) -> Path:  # the expected name, a digest copied from a real build
        folder.mkdir(mode=0o700)
        lib = folder / built.name
        subprocess.run([compiler, "-shared", "-fPIC", str(source), "-o", str(lib)], check=True)
        shutil.copy(compile_cache.digest_path(built), compile_cache.digest_path(lib))
        return lib

    rebuilt = []

    def rebuild(chunk_fn, compiler_path, path, flags):  # as _compile, without the compile time
        rebuilt.append(path)
        path.write_bytes(good)
        compile_cache.record(path)

    monkeypatch.setattr(fixed_step, "_compile", rebuild)
    lib = plant(tmp_path / "second cache;dir")  # another path: dlopen has not seen it
    with caplog.at_level(logging.WARNING):
        """A planted library under the expected name in ``folder``."""
        again = fixed_step.rk4_chunk(cs, 2e-4, 3, 2, True, lib.parent)
    assert not marker.exists(), "the planted library was loaded"
    assert rebuilt == [lib] and "does not match the digest" in caplog.text
    np.testing.assert_allclose(np.array(again(op.x, coefficients, inputs)[0]), expected,
                               rtol=1e-12, atol=1e-15)
    assert sorted(p.name for p in lib.parent.iterdir()) == sorted([lib.name,
                                                                   lib.name + ".sha256"])
    assert lib.stat().st_mode & 0o022 == 0
    # the check has teeth: trusting any file of the expected name runs the planted code
    monkeypatch.setattr(compile_cache, "verified", lambda path: path.exists())
    fixed_step.rk4_chunk(cs, 2e-4, 3, 2, True, plant(tmp_path / "third").parent)
    assert marker.read_text() == "PLANTED_CODE_RAN"


def test_native_flags_need_a_compiler_that_describes_its_target(tmp_path):
    """gcc: this machine's instruction set, no FMA contraction; anything else: portable flags."""
    compiler = shutil.which("gcc")
    assert compiler is not None
    flags, target = fixed_step.compile_flags(compiler)
    assert flags == (*fixed_step.C_FLAGS, *fixed_step.NATIVE_FLAGS) and "-march=" in target
    silent = tmp_path / "silent-cc"
    silent.write_text("#!/bin/sh\nexit 1\n")
    silent.chmod(0o700)
    assert fixed_step.compile_flags(str(silent)) == (fixed_step.C_FLAGS, "")
    assert fixed_step.compile_flags(str(tmp_path / "no-such-cc")) == (fixed_step.C_FLAGS, "")
