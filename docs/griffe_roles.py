r"""Griffe extension: the docstrings' Sphinx roles as cross-references in the API pages.

pinflex's docstrings write references the Sphinx way (``:class:`Robot```,
``:func:`~pinflex.fileio.check_output_paths```, ``:meth:`Delta.modes```, ``:data:``,
``:attr:``, ``:mod:``, ``:exc:``, ``:obj:``) and inline maths as ``:math:`...```.
mkdocstrings reads Markdown, where those would show raw. This extension rewrites
each docstring once the package is loaded (the source is never changed):

- a role becomes an mkdocs-autorefs *optional* reference to the full dotted path:
  a link when that object has a page in the site, plain code otherwise (never a
  broken-link warning under ``mkdocs build --strict``);
- a short name is resolved as Python would from where the docstring is: the
  enclosing class's and module's own names and imports, then a name that only one
  object of the package has; a name that resolves to nothing is plain code;
- the shown text follows Sphinx: ``~`` keeps the last component, functions and
  methods get ``()``, ``title <target>`` shows the title;
- ``:math:`x``` becomes ``\(x\)`` (MathJax through arithmatex) and a
  ``.. math::`` block a displayed ``\[...\]``.

Text inside inline literals (double backquotes) and fenced code is left alone.
Loaded by mkdocstrings-python's ``extensions`` option in ``mkdocs.yml``.
"""

from __future__ import annotations

import html
import re
from collections import defaultdict
from typing import Any

import griffe

ROLES = ("class", "func", "meth", "data", "attr", "mod", "exc", "obj", "const")
"""Sphinx's Python-domain roles that become cross-references."""

CALLABLE_ROLES = ("func", "meth")
"""Roles whose shown text gets ``()`` (Sphinx's ``add_function_parentheses``)."""

ROLE = re.compile(r":(?:py:)?(?P<role>" + "|".join(ROLES) + r"|math):`(?P<body>[^`]+)`")
"""A role with its body: ``:class:`X```, ``:py:func:`~a.b```, ``:math:`x^2```."""

LITERAL = re.compile(r"``.+?``|```.*?```", re.DOTALL)
"""Spans left as they are: inline literals and fenced code."""

MATH_BLOCK = re.compile(r"^(?P<indent>[ \t]*)\.\. math::[ \t]*\n(?P<body>(?:(?:(?P=indent)[ \t]+"
                        r"[^\n]*)?\n)+)", re.MULTILINE)
"""A ``.. math::`` directive and its indented body (blank lines included)."""

TITLED = re.compile(r"^(?P<title>.+?)\s*<(?P<target>[^<>]+)>$")
"""``title <target>``."""


class Resolver:
    """Full dotted paths of the names a docstring mentions, within one package."""

    def __init__(self, package: griffe.Module) -> None:
        self.package = package.path
        self.by_name: dict[str, set[str]] = defaultdict(set)
        self._index(package)

    def _index(self, obj: griffe.Object) -> None:
        for member in obj.members.values():
            if member.is_alias:
                continue
            self.by_name[member.name].add(member.path)
            self._index(member)

    def _inside(self, path: str) -> bool:
        return path == self.package or path.startswith(self.package + ".")

    def resolve(self, target: str, where: griffe.Object) -> str | None:
        """The full path of ``target`` as written in ``where``'s docstring, or None."""
        target = target.lstrip(".")
        if self._inside(target):
            return target
        first, _, rest = target.partition(".")
        scope: griffe.Object | None = where
        while scope is not None:
            member = scope.members.get(first)
            if member is not None:
                path = member.target_path if member.is_alias else member.path
                full = f"{path}.{rest}" if rest else path
                return full if self._inside(full) else None
            scope = scope.parent
        candidates = self.by_name.get(target.rpartition(".")[2], set())
        matching = [p for p in candidates if p == target or p.endswith("." + target)]
        return matching[0] if len(matching) == 1 else None


def shown(role: str, body: str) -> tuple[str, str]:
    """The text a role shows and the target it names (Sphinx's conventions)."""
    titled = TITLED.match(body)
    if titled:
        return titled["title"], titled["target"].strip()
    target = body.strip().lstrip("!")
    text = target.lstrip("~").rpartition(".")[2] if target.startswith("~") else target
    target = target.lstrip("~")
    if role in CALLABLE_ROLES and not text.endswith(")"):
        text += "()"
    return text, target


def _role(match: re.Match, where: griffe.Object, resolver: Resolver) -> str:
    role, body = match["role"], match["body"]
    if role == "math":
        return f"\\({body}\\)"
    text, target = shown(role, body)
    code = f"<code>{html.escape(text)}</code>"
    path = resolver.resolve(target, where)
    if path is None:
        return code
    return f'<autoref identifier="{html.escape(path)}" optional>{code}</autoref>'


def _math_block(match: re.Match) -> str:
    indent = match["indent"]
    lines = [line.strip() for line in match["body"].splitlines() if line.strip()]
    return f"{indent}\\[\n" + "".join(f"{indent}{line}\n" for line in lines) + \
        f"{indent}\\]\n\n"


def render_roles(text: str, where: griffe.Object, resolver: Resolver) -> str:
    """``text`` (a docstring) with every role and maths directive rewritten (see the module)."""
    text = MATH_BLOCK.sub(_math_block, text)
    out, last = [], 0
    for literal in LITERAL.finditer(text):
        out.append(ROLE.sub(lambda m: _role(m, where, resolver), text[last:literal.start()]))
        out.append(literal.group(0))
        last = literal.end()
    out.append(ROLE.sub(lambda m: _role(m, where, resolver), text[last:]))
    return "".join(out)


def _objects(obj: griffe.Object) -> Any:
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)


class SphinxRoles(griffe.Extension):
    """Rewrites the roles of every docstring of a loaded package (see the module)."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        """Rewrite every docstring of ``pkg`` once it is loaded whole."""
        resolver = Resolver(pkg)
        for obj in _objects(pkg):
            if obj.docstring is not None:
                obj.docstring.value = render_roles(obj.docstring.value, obj, resolver)
