"""MkDocs hooks: pages generated from the code, so that they cannot drift from it.

A page asks for a generated section with a marker line (an HTML comment, invisible
if the hook does not run): ``<!-- pinflex:robot-file -->`` (every robot-file key,
its default, unit and meaning, from :data:`pinflex.robot_keys.KEYS`; the rotary
Delta's, ``<!-- pinflex:robot-file-rotary -->``, and a URDF robot's override keys,
``<!-- pinflex:robot-file-urdf -->``),
``<!-- pinflex:cli -->`` (the ``--help`` of every command, from the parsers) and
``<!-- pinflex:examples -->`` (each example script with its docstring).
"""

from __future__ import annotations

import ast
import io
import os
from contextlib import redirect_stdout
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

HELP_COLUMNS = "88"
"""Width argparse wraps the command help to."""


def _tables(params: object, keys: dict, sections: dict) -> str:
    from pinflex.params import _toml_value

    out = []
    for section, values in params.to_dict().items():  # type: ignore[attr-defined]
        if section == "robot":
            continue
        out += [f"### `[{section}]`", "", sections[section].rstrip(".") + ".", "",
                "| key | default | unit | meaning |", "|---|---|---|---|"]
        for name, value in values.items():
            key = keys[f"{section}.{name}"]
            meaning = key.meaning.replace("|", "\\|")
            out.append(f"| `{name}` | `{_toml_value(value)}` | {key.unit} | {meaning} |")
        out.append("")
    return "\n".join(out)


def _robot_file() -> str:
    from pinflex.params import DeltaParameters
    from pinflex.robot_keys import KEYS, SECTIONS

    return _tables(DeltaParameters(), KEYS, SECTIONS)


def _robot_file_rotary() -> str:
    from pinflex.params_rotary import RotaryDeltaParameters
    from pinflex.robot_keys import ROTARY_KEYS, ROTARY_SECTIONS

    return _tables(RotaryDeltaParameters(), ROTARY_KEYS, ROTARY_SECTIONS)


def _robot_file_urdf() -> str:
    from pinflex.robot_keys import URDF_KEYS, URDF_SECTIONS

    out = []
    for section, title in URDF_SECTIONS.items():
        out += [f"### `[{section}]`", "", title.rstrip(".") + ".", "",
                "| key | unit | meaning |", "|---|---|---|"]
        for name, key in URDF_KEYS.items():
            if name.partition(".")[0] == section:
                meaning = key.meaning.replace("|", "\\|")
                out.append(f"| `{name.partition('.')[2]}` | {key.unit} | {meaning} |")
        out.append("")
    return "\n".join(out)


def _cli() -> str:
    from pinflex.cli.main import COMMANDS, build_parser

    os.environ["COLUMNS"] = HELP_COLUMNS
    out = ["## `pinflex`", "", "```text", build_parser().format_help().rstrip(), "```", ""]
    for name in COMMANDS:
        parser = build_parser(name)
        sub = next(a for a in parser._actions if a.dest == "command")
        out += [f"## `pinflex {name}`", "", "```text",
                sub.choices[name].format_help().rstrip(), "```", ""]
    return "\n".join(out)


def _examples() -> str:
    out = []
    for path in sorted((ROOT / "examples").glob("*.py")):
        source = path.read_text()
        doc = ast.get_docstring(ast.parse(source)) or ""
        title = doc.splitlines()[0].rstrip(".") if doc else path.stem
        out += [f"## {title}", "", f"`examples/{path.name}`, run as "
                f"`python examples/{path.name}`.", "", *doc.splitlines()[1:], "",
                "```python", source.rstrip(), "```", ""]
    return "\n".join(out)


GENERATORS = {
    "<!-- pinflex:robot-file -->": _robot_file,
    "<!-- pinflex:robot-file-rotary -->": _robot_file_rotary,
    "<!-- pinflex:robot-file-urdf -->": _robot_file_urdf,
    "<!-- pinflex:cli -->": _cli,
    "<!-- pinflex:examples -->": _examples,
}
"""Marker line -> the function that writes its section (Markdown)."""


def on_page_markdown(markdown: str, **_: object) -> str:
    """Replace each marker line by its generated section."""
    for marker, generate in GENERATORS.items():
        if marker in markdown:
            with redirect_stdout(io.StringIO()):
                markdown = markdown.replace(marker, generate())
    return markdown
