"""The standalone HTML page of a scene: opens from disk, offline, with no server.

It is meshcat's static page (its JavaScript inlined) with the commands decoded synchronously
(each large value, such as a mesh drawn several times, stored once), then a short script that
frames the camera and reads two optional URL fragment parameters: `#t=2.5` pauses the
animation at 2.5 s, `hide=robot,path` hides parts of the scene (robot, markers, path, grid,
axes).
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import meshcat
import umsgpack

from ..errors import AltsPinError
from .camera import three
from .verdict import box as verdict_box

if TYPE_CHECKING:
    from .scene import Scene

_MAIN_JS = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#alts-pin-caption {{ position: absolute; left: 8px; top: 6px; font: 13px sans-serif;
  color: #222; background: rgba(255, 255, 255, 0.7); padding: 2px 6px; border-radius: 3px; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="alts-pin-caption">{caption}</div>
{verdict}
<script>
{main_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  // The scene, decoded synchronously (meshcat's own page fetches data: URLs asynchronously):
  // every object exists before the camera and the animation time are set below. A command is
  // a list of pieces: base64 text, or the number of a shared blob (a mesh used several times
  // is stored once).
  var blobs = {blobs};
  var commands = {commands};
  function decode(text) {{
    var s = atob(text), bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) bytes[j] = s.charCodeAt(j);
    return bytes;
  }}
  var decoded = {{}};
  for (var i = 0; i < commands.length; i++) {{
    var pieces = commands[i].map(function (p) {{
      if (typeof p === "string") return decode(p);
      if (!(p in decoded)) decoded[p] = decode(blobs[p]);
      return decoded[p];
    }});
    var size = pieces.reduce(function (n, p) {{ return n + p.length; }}, 0);
    var bytes = new Uint8Array(size), at = 0;
    pieces.forEach(function (p) {{ bytes.set(p, at); at += p.length; }});
    viewer.handle_command_bytearray(bytes);
  }}
  var cam = {camera};
  viewer.controls.target.set(cam.target[0], cam.target[1], cam.target[2]);
  viewer.camera.position.set(cam.position[0], cam.position[1], cam.position[2]);
  viewer.controls.update();
  var nodes = {nodes};
  var opts = {{t: {time}, hide: {hide}}};
  var query = (window.location.hash || "").replace(/^#/, "").split("&");
  for (var k = 0; k < query.length; k++) {{
    var kv = query[k].split("=");
    if (kv[0] === "t" && kv.length > 1 && !isNaN(parseFloat(kv[1]))) opts.t = parseFloat(kv[1]);
    if (kv[0] === "hide" && kv.length > 1) opts.hide = opts.hide.concat(kv[1].split(","));
  }}
  opts.hide.forEach(function (name) {{
    if (nodes[name]) viewer.scene_tree.find(nodes[name]).set_property("visible", false);
  }});
  if (opts.t !== null) {{
    viewer.animator.pause();
    viewer.animator.seek(opts.t);
    viewer.animator.display_progress(opts.t);
  }}
  viewer.set_dirty();
}})();
</script>
</body>
</html>
"""


#: A page larger than this opens slowly (tens of seconds) and weighs on a notebook: say so.
LARGE_PAGE = 10_000_000


def large_page_note(path: Path, meshes: str) -> str | None:
    """A line for a page over `LARGE_PAGE` bytes (what to do about it), else None."""
    size = path.stat().st_size
    if size <= LARGE_PAGE:
        return None
    what = (
        "without --full-meshes (meshes='full' in Python) the meshes are simplified"
        if meshes == "full"
        else "its meshes are simplified already; the animation and the robot's many parts "
        "make up the rest"
    )
    return f"{path} is {size / 1e6:.1f} MB, more than a browser opens quickly: {what}"


def render(scene: Scene, time: float | None, hide: tuple[str, ...]) -> str:
    """The page of `scene`, paused at `time` (s) unless None, with the parts `hide` hidden."""
    r = scene.result
    nodes = scene.parts
    unknown = sorted(set(hide) - set(nodes))
    if unknown:
        raise AltsPinError(f"cannot hide {', '.join(unknown)}: choose from {', '.join(nodes)}")
    if time is not None and not math.isfinite(float(time)):
        raise AltsPinError(f"time must be a finite number of seconds, got {time}")
    cam = scene.camera
    vias = ", ".join(f"{v.t:g} s" for v in r.vias) or "none"
    caption = f"{r.robot} · {r.method} · via {vias} · {scene.duration:g} s"
    return _PAGE.format(
        title=html.escape(f"alts-pin: {r.robot} ({r.method}, seed {r.seed})"),
        caption=html.escape(caption),
        verdict=verdict_box(r),
        main_js=_MAIN_JS.read_text(encoding="utf-8"),
        **_shared(scene._recorder.commands()),
        camera=json.dumps({"target": three(cam["target"]), "position": three(cam["position"])}),
        nodes=json.dumps(nodes),
        time="null" if time is None else repr(float(time)),
        hide=json.dumps(list(hide)),
    )


#: A string or binary value this long or longer is stored once in the page, however often the
#: scene uses it (a mesh file's text, a mesh's vertices, a texture).
SHARED_BYTES = 1024


def _shared(commands: list[bytes]) -> dict[str, str]:
    """The page's `blobs` (each large value once, base64) and `commands` (lists of base64
    pieces and blob numbers that concatenate to each msgpack command)."""
    blobs: dict[bytes, int] = {}
    out = []
    for packed in commands:
        pieces: list[str | int] = []
        at = 0
        for value in _large_values(umsgpack.unpackb(packed)):
            blob = umsgpack.packb(value)
            where = packed.find(blob, at)
            if where < 0:  # pragma: no cover - packb of a part is a slice of packb of the whole
                continue
            pieces.append(_b64(packed[at:where]))
            pieces.append(blobs.setdefault(blob, len(blobs)))
            at = where + len(blob)
        pieces.append(_b64(packed[at:]))
        out.append([p for p in pieces if p != ""])
    return {
        "blobs": json.dumps([_b64(b) for b in blobs]),
        "commands": json.dumps(out, separators=(",", ":")),
    }


def _large_values(node: object) -> Iterator[object]:
    """The strings, bytes and msgpack extensions of at least `SHARED_BYTES` in `node`, in the
    order msgpack writes them."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _large_values(k)
            yield from _large_values(v)
    elif isinstance(node, list | tuple):
        for v in node:
            yield from _large_values(v)
    elif isinstance(node, str | bytes) and len(node) >= SHARED_BYTES:
        yield node
    elif isinstance(node, umsgpack.Ext) and len(node.data) >= SHARED_BYTES:
        yield node


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")
