"""Packaging: the declared dependencies and extras match the imports; licence, browser, cache."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from pinflex.coupled.compile_cache import cache_directory
from pinflex.exceptions import ConfigError
from pinflex.visual import browser

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]

IMPORT_NAMES = {"pin": {"pinocchio"}, "u-msgpack-python": {"umsgpack"},
                "dask[distributed]": {"dask", "distributed"},
                "meshcat": {"meshcat", "IPython"}}  # meshcat requires IPython (notebook cells)
"""Distribution name -> the modules pinflex imports from it, where they differ."""


def _modules(requirement: str) -> set[str]:
    name = requirement.split(";")[0].split(">")[0].split("=")[0].split("<")[0].strip()
    return IMPORT_NAMES.get(name, {name})


def _imports() -> dict[str, set[str]]:
    """Third-party modules imported by pinflex: 'top' (module level) and 'lazy' (in functions)."""
    found: dict[str, set[str]] = {"top": set(), "lazy": set()}
    for path in (ROOT / "pinflex").rglob("*.py"):
        tree = ast.parse(path.read_text())
        lazy = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lazy |= {id(n) for n in ast.walk(node)}
            if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
                lazy |= {id(n) for n in ast.walk(node)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top == "pinflex" or top in sys.stdlib_module_names:
                    continue
                found["lazy" if id(node) in lazy else "top"].add(top)
    return found


def test_dependencies_and_extras_match_the_imports():
    """Dependencies and extras match the imports."""
    required = set().union(*(_modules(r) for r in PROJECT["dependencies"]))
    extras = set().union(*(_modules(r) for name, reqs in PROJECT["optional-dependencies"].items()
                           if name != "dev" for r in reqs))
    imports = _imports()
    assert imports["top"] <= required, imports["top"] - required
    assert imports["lazy"] <= required | extras, imports["lazy"] - required - extras
    assert not (imports["top"] & extras), "an optional module is imported at module level"
    assert required - imports["top"] - imports["lazy"] == set(), "a dependency nobody imports"
    assert "pillow" not in " ".join(PROJECT["dependencies"])  # only a test uses it


def test_licence_and_python_version():
    """Licence and python version."""
    assert PROJECT["license"] == "BSD-3-Clause" and PROJECT["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License") and "pinflex developers" in text
    assert PROJECT["requires-python"] == ">=3.11"  # tomllib is imported unconditionally
    assert not any("tomli" in r for r in PROJECT["dependencies"])
    assert (ROOT / "pinflex" / "py.typed").is_file()


def _executable(path: Path) -> Path:
    path.write_text("#!/bin/sh\n")
    path.chmod(0o755)
    return path


def test_chromium_from_the_environment_or_path(tmp_path, monkeypatch):
    """Chromium from the environment or path."""
    fake = _executable(tmp_path / "my-chrome")
    monkeypatch.setenv(browser.CHROMIUM_ENV, str(fake))
    assert browser.find_chromium() == fake
    monkeypatch.setenv(browser.CHROMIUM_ENV, str(tmp_path / "none"))
    with pytest.raises(ConfigError, match="PINFLEX_CHROMIUM = .*no such file"):
        browser.find_chromium()
    monkeypatch.delenv(browser.CHROMIUM_ENV)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    on_path = _executable(bin_dir / "chromium-browser")
    monkeypatch.setenv("PATH", str(bin_dir))
    assert browser.find_chromium() == on_path
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert browser.find_chromium() is None
    page = tmp_path / "p.html"
    page.write_text("<p>x</p>")
    with pytest.raises(ConfigError, match="Chromium is not on PATH.*PINFLEX_CHROMIUM"):
        browser.screenshot(page, tmp_path / "p.png")


def test_compile_cache_in_the_user_cache_folder(tmp_path, monkeypatch):
    """Compile cache in the user cache folder."""
    import platformdirs

    monkeypatch.delenv("PINFLEX_CACHE", raising=False)
    assert cache_directory() == Path(platformdirs.user_cache_dir("pinflex", appauthor=False))
    monkeypatch.setenv("PINFLEX_CACHE", str(tmp_path))
    assert cache_directory() == tmp_path


README_IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)")
"""The target of a Markdown image."""


def test_readme_images_are_absolute_urls_of_files_in_the_repository():
    """Every README image shows on the package index: ``<Repository>/raw/HEAD/<a tracked file>``.

    The package index renders the README without the repository, so a relative image
    would not show there; the repository URL is written once, in ``[project.urls]``.
    """
    raw = PROJECT["urls"]["Repository"].rstrip("/") + "/raw/HEAD/"
    images = README_IMAGE.findall((ROOT / "README.md").read_text(encoding="utf-8"))
    assert len(images) >= 12  # the mode shape and the report's figures
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    tracked = set(listed.stdout.splitlines()) if listed.returncode == 0 else None  # a checkout

    def in_repository(path: str) -> bool:
        return (ROOT / path).is_file() and (tracked is None or path in tracked)

    wrong = [url for url in images if not (url.startswith(raw) and in_repository(url[len(raw):]))]
    assert wrong == [], f"README images not under {raw} or not a tracked file: {wrong}"
    assert README_IMAGE.findall("![x](docs/mode_shape.png)")[0] == "docs/mode_shape.png"
