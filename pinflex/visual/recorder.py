"""An in-memory meshcat window: keeps the scene and writes it as one offline HTML file.

:class:`SceneRecorder` stands where meshcat's ZMQ window would: a
``meshcat.Visualizer(window=SceneRecorder())`` sends its commands here, and
the recorder keeps the latest object, transform, properties and animation of
every path exactly as meshcat's server does. :meth:`SceneRecorder.static_html`
then packs them with meshcat's viewer script into a self-contained page (every
command is an inline ``data:`` URL), without a server, a port or a thread.
Commands can be forwarded to a live window at the same time.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

import meshcat
import msgpack
import umsgpack

from pinflex.fileio import atomic_write_text

VIEWER_SCRIPT = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
"""meshcat's bundled viewer (three.js included), inlined into every exported page."""

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}
{extra_style}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
</script>
</body>
</html>
"""

_COMMAND = (
    'fetch("data:application/octet-binary;base64,{}").then(r => r.arrayBuffer())'
    ".then(b => viewer.handle_command_bytearray(new Uint8Array(b)));\n"
)


def _ext(value: Any) -> msgpack.ExtType:
    """The packed arrays of meshcat (``umsgpack.Ext``) as the C packer's extension type."""
    if isinstance(value, umsgpack.Ext):
        return msgpack.ExtType(value.type, value.data)
    raise TypeError(f"cannot pack {type(value).__name__} into a meshcat command")


def _pack(data: Any) -> bytes:
    """A meshcat command's MessagePack bytes: those of ``umsgpack.packb``, by the C packer.

    The same encoding (float64 floats, smallest integers, str and bin types, maps in
    order); meshcat's array extensions carried over. ~20x faster on a mode animation.
    """
    return msgpack.packb(data, default=_ext)


class _Node(dict):
    """One path of the scene tree: its children and its latest drawing commands."""

    def __init__(self) -> None:
        super().__init__()
        self.object: bytes | None = None
        self.transform: bytes | None = None
        self.properties: list[bytes] = []
        self.animation: bytes | None = None

    def walk(self):
        yield self
        for child in self.values():
            yield from child.walk()


class SceneRecorder:
    """A meshcat window that records the scene (and optionally forwards to a live one).

    Args:
        forward: a live meshcat window (``Visualizer().window``) that also
            receives every command, or ``None``.
    """

    def __init__(self, forward: Any | None = None) -> None:
        self.forward = forward
        self.tree = _Node()
        self.commands_sent = 0

    @property
    def web_url(self) -> str | None:
        """URL of the forwarded live viewer, or ``None``."""
        return getattr(self.forward, "web_url", None)

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = command.lower()
        packed = _pack(data)
        kind = data["type"]
        path = [p for p in data["path"].split("/") if p]
        self.commands_sent += 1
        if kind == "delete":
            if path:
                parent = self._find(path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = _Node()
        else:
            node = self._find(path)
            if kind == "set_object":
                node.object = packed
                node.properties = []
            elif kind == "set_transform":
                node.transform = packed
            elif kind == "set_property":
                node.properties.append(packed)
            elif kind == "set_animation":
                node.animation = packed
        if self.forward is not None:
            self.forward.send(command)

    def _find(self, path: list[str]) -> _Node:
        node = self.tree
        for name in path:
            node = node.setdefault(name, _Node())
        return node

    def packed_commands(self) -> list[bytes]:
        """The recorded commands in replay order: objects, properties, transforms, then animations.

        The animation comes last so that it finds every object it moves and is not
        overridden by a later static transform.
        """
        out: list[bytes] = []
        animations: list[bytes] = []
        for node in self.tree.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return out + animations

    def static_html(self, title: str = "pinflex", controls: bool = True) -> str:
        """A self-contained HTML page of the scene: opens offline in any browser.

        Args:
            title: the page title.
            controls: show meshcat's control panel (scene tree, animation time slider);
                ``False`` for clean screenshots.
        """
        commands = "".join(
            _COMMAND.format(base64.b64encode(c).decode("ascii")) for c in self.packed_commands()
        )
        script = VIEWER_SCRIPT.read_text(encoding="utf-8")
        extra = "" if controls else ".dg.main {display: none;}"
        return _PAGE.format(title=title, script=script, commands=commands, extra_style=extra)

    def write_html(self, path: str | Path, title: str = "pinflex", controls: bool = True) -> Path:
        """Write :meth:`static_html` to ``path`` atomically; returns the path."""
        return atomic_write_text(path, self.static_html(title, controls))
