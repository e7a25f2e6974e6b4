"""A Meshcat window without a server, and the self-contained HTML page of its scene.

:class:`SceneRecorder` takes the commands a ``meshcat.Visualizer`` sends and keeps the scene
tree as meshcat's ZMQ server does, so ``Visualizer(window=SceneRecorder())`` builds a scene
with no process, port or browser, and ``vis.static_html()`` returns the page: three.js and the
Meshcat viewer inlined, the scene as base64 msgpack commands replayed in order when the page
loads. The page opens offline.

The page understands a URL fragment: ``page.html#t=3.5`` shows the replay paused at 3.5 s (the
time slider of the Animations panel still works); without it the animation plays.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

#: what the page runs after the scene: the ``#t=`` fragment, and a small time readout
TIME_CONTROL_JS = """
(function () {
  var readout = document.getElementById("ffplan-time");
  function requestedTime() {
    var m = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
    return m ? parseFloat(m[1]) : null;
  }
  function apply() {
    var animator = viewer.animator;
    if (!animator || animator.actions.length === 0) {
      setTimeout(apply, 20);
      return;
    }
    var t = requestedTime();
    if (t !== null) {
      animator.pause();
      animator.seek(t);
      animator.display_progress(t);
    }
    document.body.setAttribute("data-ffplan-ready", "1");
  }
  function tick() {
    if (readout && viewer.animator) {
      readout.textContent = "t = " + viewer.animator.time.toFixed(2) + " s";
    }
    requestAnimationFrame(tick);
  }
  window.addEventListener("hashchange", apply);
  apply();
  tick();
})();
"""

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#ffplan-caption {{ position: absolute; left: 8px; bottom: 6px; color: #fff;
  font: 13px sans-serif; text-shadow: 0 0 3px #000; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="ffplan-caption">{caption} &middot; <span id="ffplan-time"></span></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
// decoded synchronously and in order (meshcat's own page uses one fetch() per command)
function ffplanCommand(b64) {{
  var s = atob(b64), bytes = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
{commands}
</script>
<script>
{control_js}
</script>
</body>
</html>
"""


class SceneRecorder:
    """A stand-in for meshcat's ``ViewerWindow`` that records the scene in memory.

    Args:
        title: page title.
        caption: one line shown over the scene (e.g. the run's name and result).
    """

    def __init__(self, title: str = "ffplan replay", caption: str = "") -> None:
        self.tree = SceneTree()
        self.title = title
        self.caption = caption

    def send(self, command: Any) -> None:
        """Apply one Meshcat command (what ``ViewerWindow.send`` would send to the server)."""
        data = command.lower()
        packed = umsgpack.packb(data)
        path = [p for p in data["path"].split("/") if p]
        kind = data["type"]
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"unsupported Meshcat command '{kind}'")

    def get_scene(self) -> str:
        """The self-contained HTML page of the scene (``Visualizer.static_html``)."""
        commands = []
        for node in walk(self.tree):
            blobs = [node.object, *node.properties, node.transform, node.animation]
            commands += [_command_js(b) for b in blobs if b is not None]
        return PAGE.format(title=html.escape(self.title), caption=html.escape(self.caption),
                           viewer_js=_viewer_js(), commands="\n".join(commands),
                           control_js=TIME_CONTROL_JS)

    def open(self) -> None:
        """Nothing to open: there is no server (``Visualizer.open`` calls this)."""

    def wait(self) -> str:
        """No browser will connect: there is no server."""
        return "ok"


def _command_js(packed: bytes) -> str:
    return f'ffplanCommand("{base64.b64encode(packed).decode("ascii")}");'


def _viewer_js() -> str:
    """Meshcat's bundled viewer (three.js included), ~0.85 MB."""
    dist = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    # a literal "</script>" inside the bundle would end the inline script early
    return dist.read_text(encoding="utf-8").replace("</script>", "<\\/script>")
