"""Helpers of the tests that run ``pinflex`` in-process and build robot files.

``run_cli`` captures one in-process run without pytest's ``capsys`` (which a
module-scoped fixture cannot take); ``rotary_and_urdf`` writes the rotary Delta's
robot file, its URDF (``pinflex urdf``) and a ``[robot] urdf`` file of that URDF,
the pair of the tests that check a URDF robot against its kind. ``PRINTER`` is the
printer-like example robot.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

from pinflex.cli.main import main

PRINTER = Path(__file__).resolve().parents[1] / "examples" / "printer_delta.toml"
"""The printer-like linear Delta shipped as an example robot file."""


def run_cli(*argv: object) -> tuple[int, str, str]:
    """Run ``pinflex`` in-process: (exit status, stdout, stderr); arguments through ``str``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def rotary_and_urdf(directory: Path, rotary_extra: str = "",
                    urdf_extra: str = "") -> tuple[Path, Path]:
    """The rotary Delta's robot file and a ``[robot] urdf`` file of its URDF, in ``directory``.

    ``rotary_extra`` and ``urdf_extra`` are TOML tables appended to each file.
    """
    rotary = directory / "rotary.toml"
    rotary.write_text('[robot]\nkind = "rotary_delta"\n' + rotary_extra)
    status, _, err = run_cli("urdf", "--config", rotary, "--out", directory / "rotary.urdf")
    assert status == 0, err
    generic = directory / "generic.toml"
    generic.write_text('[robot]\nurdf = "rotary.urdf"\n' + urdf_extra)
    return rotary, generic
