"""The documentation site: built with MkDocs in strict mode, then looked at in Chromium.

The build runs the generators of ``docs/hooks.py`` (robot-file keys, command help,
examples) and mkdocstrings over the API pages; ``--strict`` turns every warning
(a broken link, a docstring mkdocstrings cannot read) into a failure. The front
page and one API page are then rendered by headless Chromium.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import mkdocs  # noqa: F401 - the docs extra (.ci/run installs it); no silent skip
import numpy as np
import pytest
from PIL import Image

from pinflex.cli.main import COMMANDS
from pinflex.robot_keys import KEYS
from pinflex.visual.browser import screenshot

ROOT = Path(__file__).resolve().parents[1]

SIZE = (1000, 700)
"""Viewport of the screenshots [px]."""


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """Fixture: site."""
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "WARNING" not in done.stderr
    return out


def test_generated_pages_cover_the_code(site):
    """Generated pages cover the code."""
    robot = (site / "robot-file" / "index.html").read_text()
    for key in KEYS:
        assert f"<code>{key.split('.')[1]}</code>" in robot
    cli = (site / "cli" / "index.html").read_text()
    for name in COMMANDS:
        assert f"pinflex {name}" in cli
    tutorials = (site / "tutorials" / "index.html").read_text()
    for example in (ROOT / "examples").glob("*.py"):
        assert f"examples/{example.name}" in tutorials
    notebook = (site / "notebooks" / "quickstart" / "index.html").read_text()
    assert "data:image/png" in notebook and "rod_1a__midspan_y" in notebook
    api = (site / "api" / "linear" / "index.html").read_text()
    assert "to_control" in api and "from_control" in api


def _pixels(png: Path) -> np.ndarray:
    return np.asarray(Image.open(png).convert("RGB"), dtype=float)


def test_front_page_and_an_api_page_render_in_chromium(site, tmp_path):
    """Front page and an api page render in chromium."""
    front = _pixels(screenshot(site / "index.html", tmp_path / "front.png", *SIZE))
    api = _pixels(screenshot(site / "api" / "linear" / "index.html", tmp_path / "api.png",
                             *SIZE))
    for img in (front, api):
        assert img.shape == (SIZE[1], SIZE[0], 3)
        # Material's header: a band of its indigo primary colour (#4051b5) across the top
        top = img[5:40, :, :].reshape(-1, 3)
        indigo = np.all(np.abs(top - [64, 81, 181]) < 30, axis=1)
        assert indigo.mean() > 0.5, indigo.mean()
        # below it a page with text: mostly white, with many dark pixels (glyphs)
        body = img[80:, :, :]
        dark = np.all(body < 120, axis=2).mean()
        assert np.all(body > 240, axis=2).mean() > 0.5 and dark > 0.005, dark
    assert np.abs(front - api).mean() > 1.0  # two different pages


def _griffe_roles():
    """The docs' griffe extension (``docs/griffe_roles.py``), loaded from its file."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("griffe_roles", ROOT / "docs" /
                                                  "griffe_roles.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ROLE_PACKAGE = {
    "__init__.py": "",
    "b.py": 'class Robot:\n    """A robot."""\n\n    def modes(self):\n        """Modes."""\n',
    "c.py": 'def only_here():\n    """Unique in the package."""\n',
    "a.py": "from pkg.b import Robot\nimport numpy\n\n\ndef f():\n    \"\"\"See below.\"\"\"\n",
}
"""A package whose module ``a`` imports ``Robot`` from ``b``."""


@pytest.mark.parametrize(("text", "expected"), [
    (":class:`Robot`", '<autoref identifier="pkg.b.Robot" optional><code>Robot</code></autoref>'),
    (":meth:`Robot.modes`",
     '<autoref identifier="pkg.b.Robot.modes" optional><code>Robot.modes()</code></autoref>'),
    (":func:`~pkg.a.f`", '<autoref identifier="pkg.a.f" optional><code>f()</code></autoref>'),
    (":py:func:`only_here`",
     '<autoref identifier="pkg.c.only_here" optional><code>only_here()</code></autoref>'),
    (":class:`the robot <Robot>`",
     '<autoref identifier="pkg.b.Robot" optional><code>the robot</code></autoref>'),
    (":class:`numpy.ndarray`", "<code>numpy.ndarray</code>"),
    (":data:`NOWHERE`", "<code>NOWHERE</code>"),
    (":math:`x^2`", "\\(x^2\\)"),
    ("``:class:`Robot```", "``:class:`Robot```"),
    (".. math::\n\n    a = b\n\nafter", "\\[\na = b\n\\]\n\nafter"),
])
def test_sphinx_roles_become_references(text, expected):
    """Each role becomes an optional autoref to its full path, plain code when unresolved."""
    import griffe

    roles = _griffe_roles()
    with griffe.temporary_visited_package("pkg", ROLE_PACKAGE) as pkg:
        where = pkg["a.f"]
        assert roles.render_roles(text, where, roles.Resolver(pkg)) == expected


RAW_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|exc|obj|const|math):"
                      r"(?:<code>|`)")
"""A Sphinx role as it shows in HTML when nothing rewrites it."""


def test_no_raw_sphinx_role_in_the_site(site):
    """The built site has no raw role left, and the API pages link the roles' targets."""
    raw = {str(p.relative_to(site)): RAW_ROLE.findall(p.read_text())
           for p in site.rglob("*.html")}
    assert {page: found for page, found in raw.items() if found} == {}
    coupled = (site / "api" / "coupled" / "index.html").read_text()
    assert ('href="#pinflex.coupled.system.CoupledSystem.operating_point"><code>'
            "CoupledSystem.operating_point()</code></a>") in coupled
    assert RAW_ROLE.search(":meth:<code>CoupledSystem.operating_point</code>")  # it can fail
