"""The top-level names of ``pinflex``: each resolves lazily, and the lists agree."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import pinflex

ROOT = Path(__file__).resolve().parents[1]

HEAVY = ("pinocchio", "casadi", "scipy", "matplotlib", "meshcat", "pyarrow", "yourdfpy", "dask")
"""Modules that ``import pinflex`` and the CLI's ``--help`` must not load."""


@pytest.mark.parametrize("name", sorted(pinflex._EXPORTS))
def test_every_listed_name_resolves_to_its_module(name):
    """Every listed name resolves to its module."""
    value = getattr(pinflex, name)
    assert value is getattr(importlib.import_module(pinflex._EXPORTS[name]), name)


def test_all_dir_and_type_checking_block_agree():
    """All dir and type checking block agree."""
    assert pinflex.__all__ == sorted([*pinflex._EXPORTS, "__version__"])
    assert set(pinflex.__all__) <= set(dir(pinflex))
    tree = ast.parse((ROOT / "pinflex" / "__init__.py").read_text())
    eager = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            for imp in node.body:
                eager.update({alias.name: imp.module for alias in imp.names})
    assert eager == pinflex._EXPORTS


def test_unknown_name_is_an_attribute_error():
    """Unknown name is an attribute error."""
    with pytest.raises(AttributeError, match="no attribute 'Deltaa'"):
        pinflex.Deltaa  # noqa: B018
    assert not hasattr(pinflex, "coupled_frf")


def test_version_is_written_once():
    """Version is written once."""
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" in project["project"]["dynamic"]
    assert project["tool"]["hatch"]["version"]["path"] == "pinflex/_version.py"
    tree = ast.parse((ROOT / "pinflex" / "_version.py").read_text())
    literal = [n.value.value for n in tree.body if isinstance(n, ast.Assign)
               and [t.id for t in n.targets if isinstance(t, ast.Name)] == ["__version__"]]
    assert literal == [pinflex.__version__]


def _loaded_after(code: str) -> set[str]:
    code += "\nimport sys\nprint(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    return {m.split(".")[0] for m in out}


def test_import_pinflex_loads_no_heavy_module():
    """Import pinflex loads no heavy module."""
    loaded = _loaded_after("import pinflex")
    assert not loaded & set(HEAVY), loaded & set(HEAVY)


def test_help_builds_without_the_numerical_stack():
    """Help builds without the numerical stack."""
    code = ("import contextlib, io\nfrom pinflex.cli.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(['--help'])\n    except SystemExit:\n        pass")
    loaded = _loaded_after(code)
    assert not loaded & set(HEAVY), loaded & set(HEAVY)


COMMAND_HELP_PROBE = """\
import contextlib, io, json, sys
from pinflex.cli.main import COMMANDS, main
heavy = {heavy!r}
{setup}
loaded = {{}}
for name in COMMANDS:
    with contextlib.redirect_stdout(io.StringIO()):
        status = main([name, "--help"])
    assert status == 0, (name, status)
    loaded[name] = sorted(m for m in heavy if m in sys.modules)
print(json.dumps(loaded))
"""
"""Runs every command's ``--help`` in one interpreter; the heavy modules loaded after each."""

HELP_HEAVY = ("numpy", *HEAVY)
"""Modules that no ``pinflex CMD --help`` may load (NumPy too: argparse needs none)."""


def _help_loads(setup: str = "") -> dict[str, list[str]]:
    import json

    code = COMMAND_HELP_PROBE.format(heavy=HELP_HEAVY, setup=setup)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    return json.loads(out)


def test_every_command_help_loads_no_numerical_module():
    """``pinflex CMD --help`` of every command imports no NumPy, SciPy, CasADi, Pinocchio, ..."""
    from pinflex.cli.main import COMMANDS

    loaded = _help_loads()
    assert list(loaded) == list(COMMANDS)
    assert {name: mods for name, mods in loaded.items() if mods} == {}


def test_the_help_probe_sees_a_heavy_import():
    """The probe reports what a command module would load at import (it can fail)."""
    loaded = _help_loads("import pinflex.servo.loops")
    assert {"numpy", "scipy", "casadi"} <= set(loaded["modes"])
