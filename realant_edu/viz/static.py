"""A self-contained HTML page of a meshcat scene, made without a server.

:class:`StaticScene` takes the same calls as a ``meshcat.Visualizer`` (``scene[path]``,
``set_object``, ``set_transform``, ``set_property``, ``set_animation``), keeps the latest
command per path as meshcat's server does, and writes one HTML file with meshcat's own
bundled viewer (``meshcat/viewer/dist/main.min.js``) and the commands inline. The page needs
no network and no kernel: it works from a file, in an email, or inline in a remote notebook.

Unlike meshcat's ``static_html()``, the commands are decoded in order, synchronously, so an
object is always made before its transform and properties are applied. The page also reads
``#t=SECONDS`` from its address: with it, an animation starts paused at that time (handy for
pointing at a moment of an episode, and for screenshot tests).
"""

from __future__ import annotations

import base64
from pathlib import Path as FsPath
from typing import Any

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [{commands}];
  for (var i = 0; i < commands.length; i++) {{
    var bin = atob(commands[i]);
    var bytes = new Uint8Array(bin.length);
    for (var j = 0; j < bin.length; j++) bytes[j] = bin.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  var m = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (m && viewer.animator.actions.length > 0) {{
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(m[1]));
  }}
}})();
</script>
</body>
</html>
"""


def viewer_js() -> str:
    """meshcat's bundled browser viewer (about 850 kB of JavaScript)."""
    import meshcat

    return (FsPath(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")


class _Node:
    """One path of a StaticScene, with the Visualizer's calls."""

    def __init__(self, scene: "StaticScene", path: Any) -> None:
        self.scene, self.path = scene, path

    def __getitem__(self, sub: str) -> "_Node":
        return _Node(self.scene, self.path.append(sub))

    def set_object(self, geometry: Any, material: Any = None) -> None:
        from meshcat.commands import SetObject

        self.scene._record("object", SetObject(geometry, material, self.path))

    def set_transform(self, matrix: Any) -> None:
        from meshcat.commands import SetTransform

        self.scene._record("transform", SetTransform(matrix, self.path))

    def set_property(self, key: str, value: Any) -> None:
        from meshcat.commands import SetProperty

        self.scene._record("property", SetProperty(key, value, self.path))

    def set_animation(self, animation: Any, play: bool = True, repetitions: int = 1) -> None:
        from meshcat.commands import SetAnimation

        self.scene._record("animation", SetAnimation(animation, play=play, repetitions=repetitions))


class StaticScene:
    """Collects meshcat commands and writes them as one self-contained HTML page."""

    def __init__(self) -> None:
        from meshcat.path import Path

        self._root = Path(("meshcat",))
        self._objects: dict[str, bytes] = {}
        self._properties: dict[str, dict[str, bytes]] = {}
        self._transforms: dict[str, bytes] = {}
        self._animation: bytes | None = None

    def __getitem__(self, path: str) -> _Node:
        return _Node(self, self._root.append(path))

    def _record(self, kind: str, command: Any) -> None:
        import umsgpack

        data = command.lower()
        packed = umsgpack.packb(data)
        path = data["path"]
        if kind == "object":
            self._objects[path] = packed
            self._properties.pop(path, None)  # as meshcat's server: a new object drops old properties
        elif kind == "transform":
            self._transforms[path] = packed
        elif kind == "property":
            self._properties.setdefault(path, {})[data["property"]] = packed
        else:
            self._animation = packed

    def commands(self) -> list[bytes]:
        """The packed commands, in the order the page applies them."""
        out = list(self._objects.values())
        out += [p for props in self._properties.values() for p in props.values()]
        out += list(self._transforms.values())
        if self._animation is not None:
            out.append(self._animation)
        return out

    def html(self, title: str = "RealAnt") -> str:
        """The page, as a string."""
        encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in self.commands())
        return _PAGE.format(title=title, viewer_js=viewer_js(), commands=encoded)

    def save(self, path: str | FsPath, title: str = "RealAnt") -> FsPath:
        """Write the page to ``path`` and return the path."""
        path = FsPath(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.html(title), encoding="utf-8")
        return path
