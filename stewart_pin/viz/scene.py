"""The platform's MeshCat scene, drawn through Pinocchio's MeshCat visualiser.

What is drawn: the URDF's visual geometry (:mod:`stewart_pin.urdf`: the deck box on link
``ship``, barrel and rod cylinders per leg with the rod sliding in its barrel, the platform
plate and the payload box) placed by the full Pinocchio tree of
:class:`~stewart_pin.model.StewartModel` (free-flyer ship root, six legs, platform), and
optionally a translucent *ghost* of the payload whose pose is the desired pose plus the
residual magnified ``magnify`` times (a residual of 0.01 mm shows as 1 mm at x100).

Frames: our world and ship frames have z **down**; MeshCat's scene has z up. The whole scene
hangs under the node ``stewart`` whose transform is a 180 deg rotation about the world x axis
(:data:`UPRIGHT`): north (x) stays x, east (y) is drawn as -y, down (z) as -z. Nothing else is
rotated, so every pose in the scene is the world pose.

Animations are in the inertial frame: the ship moves as recorded in ``ship_pose``, the
platform's world pose is ``ship_pose * platform_pose_in_ship``, so a well-compensated payload
stays still while the deck rolls beneath it. They use meshcat's animation API
(:class:`meshcat.animation.Animation`, keyframes at ``fps``).

A scene can be built on a live meshcat server (:class:`~stewart_pin.viz.server.MeshcatServer`)
or on an :class:`OfflineWindow`, which records the commands and writes the same standalone page
that ``Visualizer.static_html()`` gives, with no server and no port. Its page can open at a
chosen animation time (``start_time``, or a ``#t=SECONDS`` fragment in the URL), paused there.
"""

from __future__ import annotations

import base64
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..model import StewartModel
from ..states import rotation_from_rpy
from ._deps import require_meshcat

__all__ = [
    "StewartScene",
    "OfflineWindow",
    "frame_indices",
    "world_poses",
    "desired_poses",
    "ghost_pose",
    "AnimationInfo",
]

ROOT_NODE = "stewart"
MODEL_NODE = f"{ROOT_NODE}/platform"
GHOST_NODE = f"{ROOT_NODE}/ghost"

#: The scene's root transform: world (z down) to MeshCat (z up), 180 deg about x.
UPRIGHT = np.diag([1.0, -1.0, -1.0, 1.0])

GHOST_RGBA = (0.2, 0.8, 1.0, 0.3)
GHOST_SCALE = 1.03


# ---------------------------------------------------------------------- pure numpy helpers
def frame_indices(time: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the samples nearest to ``t0 + k / fps`` (k = 0, 1, ...), without repeats.

    The last sample is always included so that the animation covers the whole run.
    """
    time = np.asarray(time, dtype=float)
    if time.size == 0:
        return np.zeros(0, dtype=int)
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    span = float(time[-1] - time[0])
    count = int(np.floor(span * fps + 1e-9)) + 1
    wanted = time[0] + np.arange(count) / fps
    right = np.clip(np.searchsorted(time, wanted), 1, max(time.size - 1, 1))
    left = right - 1
    nearest = np.where(np.abs(time[left] - wanted) <= np.abs(time[right] - wanted), left, right)
    nearest = np.clip(nearest, 0, time.size - 1)
    nearest = np.unique(np.append(nearest, time.size - 1))
    return nearest


def _pose(vector: np.ndarray) -> pin.SE3:
    """x, y, z, roll, pitch, yaw -> SE3."""
    return pin.SE3(rotation_from_rpy(*vector[3:6]), np.asarray(vector[:3], dtype=float))


def world_poses(series: Mapping[str, np.ndarray], index: int) -> tuple[pin.SE3, pin.SE3]:
    """(ship in world, platform in ship) at sample ``index`` of a results series."""
    return _pose(series["ship_pose"][index]), _pose(series["platform_pose_in_ship"][index])


def desired_poses(series: Mapping[str, np.ndarray], index: int) -> pin.SE3:
    """The desired platform pose in the world at ``index``, read back from the residual.

    The simulator records ``residual = (t - t_d, rpy(R_d^T R))`` for the platform's world pose
    ``(R, t)`` and the desired one ``(R_d, t_d)``; this inverts it.
    """
    ship, platform = world_poses(series, index)
    pose = ship * platform
    residual = np.asarray(series["residual"][index], dtype=float)
    rotation = pose.rotation @ rotation_from_rpy(*residual[3:]).T
    return pin.SE3(rotation, pose.translation - residual[:3])


def ghost_pose(desired: pin.SE3, residual: np.ndarray, magnify: float) -> pin.SE3:
    """The ghost: the desired pose plus ``magnify`` times the residual (same convention)."""
    residual = np.asarray(residual, dtype=float) * float(magnify)
    return pin.SE3(
        desired.rotation @ rotation_from_rpy(*residual[3:]), desired.translation + residual[:3]
    )


# ---------------------------------------------------------------------- the offline window
_COMMANDS = ("set_transform", "set_object", "delete", "set_property", "set_animation")

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{mainminjs}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function stewartCommand(b64) {{
  var raw = atob(b64);
  var bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) {{ bytes[i] = raw.charCodeAt(i); }}
  viewer.handle_command_bytearray(bytes);
}}
var stewartCommands = {commands};
for (var k = 0; k < stewartCommands.length; k++) {{ stewartCommand(stewartCommands[k]); }}
// Open at an animation time: START_TIME below, or "#t=SECONDS" in the URL; paused there.
var stewartStartTime = {start_time};
(function () {{
  var match = /(?:^|[#&])t=([-+0-9.eE]+)/.exec(window.location.hash);
  var t = match ? parseFloat(match[1]) : stewartStartTime;
  var animator = viewer.animator;
  if (t !== null && isFinite(t) && animator.actions.length > 0) {{
    animator.play();
    animator.pause();
    animator.seek(t);
    animator.display_progress(Math.max(0, Math.min(animator.duration, t)));
  }}
  document.title = document.title + (t !== null ? " (t = " + t + " s)" : "");
}})();
</script>
</body>
</html>
"""


def _viewer_js() -> str:
    meshcat = require_meshcat()
    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


class OfflineWindow:
    """A meshcat window with no server: it keeps the scene tree the server would keep.

    ``meshcat.Visualizer(window=OfflineWindow())`` accepts every drawing command;
    ``static_html()`` then returns a standalone page (the viewer's JavaScript and the scene,
    commands decoded synchronously so that the page can seek its animation on load).

    Attributes:
        start_time: Animation time [s] the page opens at, paused (None: play from the start).
        title: The page title.
    """

    web_url = None
    server_proc = None

    def __init__(self, title: str = "stewart-pin", start_time: float | None = None) -> None:
        from meshcat.servers.tree import SceneTree

        self._tree_type = SceneTree
        self.tree = SceneTree()
        self.title = title
        self.start_time = start_time

    # The interface meshcat.Visualizer uses.
    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        kind = data["type"]
        if kind not in _COMMANDS:
            raise ValueError(f"unsupported meshcat command {kind!r}")
        packed = umsgpack.packb(data)
        path = [p for p in data["path"].split("/") if p]
        from meshcat.servers.tree import find_node

        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                if path[-1] in parent:
                    del parent[path[-1]]
            else:
                self.tree = self._tree_type()
            return
        node = find_node(self.tree, path)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def connect_zmq(self) -> None:  # pragma: no cover - part of the window interface
        pass

    def open(self):  # pragma: no cover - there is nothing to open
        return self

    def commands(self) -> list[bytes]:
        """The packed commands that rebuild the scene, in the server's order."""
        from meshcat.servers.tree import walk

        out: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out

    def get_scene(self) -> str:
        """The standalone HTML page of the scene (what ``Visualizer.static_html()`` returns)."""
        commands = [base64.b64encode(c).decode("ascii") for c in self.commands()]
        start = "null" if self.start_time is None else repr(float(self.start_time))
        return _PAGE.format(
            title=self.title.replace("<", "&lt;"),
            mainminjs=_viewer_js(),
            commands=json.dumps(commands),
            start_time=start,
        )

    def get_image(self):
        raise NotImplementedError("an offline window has no browser to take an image from")


# ---------------------------------------------------------------------- the scene
@dataclass(frozen=True)
class AnimationInfo:
    """What :meth:`StewartScene.animate` put in the scene."""

    frames: int
    fps: float
    start: float
    duration: float
    magnify: float
    peak_residual_mm: float


class StewartScene:
    """The platform drawn in a meshcat visualiser.

    Args:
        model: The platform model (its URDF's visual geometry is drawn).
        visualizer: A ``meshcat.Visualizer`` (live or on an :class:`OfflineWindow`); default
            an offline one.
        ghost: Draw the payload ghost (hidden until an animation or :meth:`show_pose` with a
            residual puts it somewhere).
    """

    def __init__(
        self, model: StewartModel | None = None, visualizer=None, ghost: bool = True
    ) -> None:
        meshcat = require_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.model = model or StewartModel()
        if visualizer is None:
            visualizer = meshcat.Visualizer(window=OfflineWindow())
        self.visualizer = visualizer
        self.visual_model = pin.buildGeomFromUrdfString(
            self.model.model, self.model.urdf_text, pin.GeometryType.VISUAL
        )
        self.viz = MeshcatVisualizer(self.model.model, None, self.visual_model)
        self.viz.initViewer(viewer=visualizer)
        self.visualizer[ROOT_NODE].set_transform(UPRIGHT)
        self.viz.loadViewerModel(rootNodeName=MODEL_NODE)
        self._payload = self._payload_geometry()
        self.has_ghost = ghost
        if ghost:
            self._add_ghost(meshcat)
        self._set_camera()
        self.animation: AnimationInfo | None = None

    # -------------------------------------------------------------- set-up
    def _payload_geometry(self) -> pin.GeometryObject:
        platform_joint = self.model.platform_joint_id
        for obj in self.visual_model.geometryObjects:
            if obj.parentJoint == platform_joint and hasattr(obj.geometry, "halfSide"):
                return obj
        raise LookupError("the URDF has no payload box on the platform link")

    def _add_ghost(self, meshcat) -> None:
        g = meshcat.geometry
        # 3 % larger than the payload: where the two coincide the ghost is a thin shell over
        # it, not a surface fighting the payload's for the same depth.
        size = tuple(float(x) for x in 2.0 * GHOST_SCALE * self._payload.geometry.halfSide)
        r, gr, b, a = GHOST_RGBA
        colour = int(r * 255) * 256**2 + int(gr * 255) * 256 + int(b * 255)
        material = g.MeshLambertMaterial(color=colour, transparent=True, opacity=a)
        self.visualizer[GHOST_NODE].set_object(g.Box(size), material)
        self.visualizer[GHOST_NODE].set_property("visible", False)

    def _set_camera(self) -> None:
        # MeshCat's camera sits in "/Cameras/default/rotated", a y-up frame: its position
        # (x, y, z) there is (x, -z, y) in the z-up scene. Look from the south-west, above.
        self.visualizer["/Cameras/default"].set_transform(
            pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.6])).homogeneous
        )
        self.visualizer["/Cameras/default/rotated/<object>"].set_property(
            "position", [3.3, 2.3, 3.3]
        )

    # -------------------------------------------------------------- poses
    def _ghost_matrix(self, pose_ghost_platform: pin.SE3) -> np.ndarray:
        return (pose_ghost_platform * self._payload.placement).homogeneous

    def show_pose(
        self,
        pose_platform_in_ship: pin.SE3 | None = None,
        pose_ship_in_world: pin.SE3 | None = None,
        residual: np.ndarray | None = None,
        magnify: float = 100.0,
    ) -> np.ndarray:
        """Place every body for a platform pose in the ship and a ship pose in the world.

        With ``residual`` (X, Y, Z, Rx, Ry, Rz of the platform's world pose error), the ghost
        is drawn at the desired pose plus ``magnify`` times the residual. Returns the tree q.
        """
        pose = pose_platform_in_ship or self.model.neutral_pose()
        ship = pose_ship_in_world or pin.SE3.Identity()
        q = self.model.configuration(pose, ship)
        self.viz.display(q)
        if self.has_ghost:
            node = self.visualizer[GHOST_NODE]
            if residual is None:
                node.set_property("visible", False)
            else:
                residual = np.asarray(residual, dtype=float)
                world = ship * pose
                desired = pin.SE3(
                    world.rotation @ rotation_from_rpy(*residual[3:]).T,
                    world.translation - residual[:3],
                )
                node.set_transform(self._ghost_matrix(ghost_pose(desired, residual, magnify)))
                node.set_property("visible", True)
        return q

    def animate(
        self,
        series: Mapping[str, np.ndarray],
        fps: float = 25.0,
        magnify: float = 100.0,
        play: bool = True,
        loop: bool = True,
    ) -> AnimationInfo:
        """Put a results series in the scene as a meshcat animation (inertial frame).

        Uses ``time``, ``ship_pose``, ``platform_pose_in_ship`` and ``residual``; samples are
        taken at ``fps`` (nearest sample). The first frame is also set as the static pose.
        """
        meshcat = require_meshcat()
        time = np.asarray(series["time"], dtype=float)
        if time.size == 0:
            raise ValueError("the results series is empty: nothing to animate")
        indices = frame_indices(time, fps)
        anim = meshcat.animation.Animation(default_framerate=fps)
        saved = self.viz.viewer
        peak = 0.0
        try:
            for i in indices:
                frame = int(round((time[i] - time[0]) * fps))
                ship, platform = world_poses(series, int(i))
                q = self.model.configuration(platform, ship)
                view = anim.at_frame(self.visualizer, frame)
                self.viz.viewer = view
                self.viz.display(q)
                if self.has_ghost:
                    residual = np.asarray(series["residual"][i], dtype=float)
                    peak = max(peak, float(np.abs(residual[:3]).max()) * 1e3)
                    desired = desired_poses(series, int(i))
                    view[GHOST_NODE].set_transform(
                        self._ghost_matrix(ghost_pose(desired, residual, magnify))
                    )
        finally:
            self.viz.viewer = saved
        ship, platform = world_poses(series, int(indices[0]))
        self.show_pose(platform, ship, series["residual"][indices[0]], magnify)
        self.visualizer.set_animation(anim, play=play, repetitions=10**6 if loop else 1)
        self.animation = AnimationInfo(
            frames=len(indices),
            fps=float(fps),
            start=float(time[0]),
            duration=float(time[indices[-1]] - time[0]),
            magnify=float(magnify),
            peak_residual_mm=peak,
        )
        return self.animation

    # -------------------------------------------------------------- output
    def static_html(self, start_time: float | None = None) -> str:
        """The standalone page (``Visualizer.static_html()``).

        Args:
            start_time: With an offline window, open the page paused at this animation time [s]
                (from the first frame); a ``#t=SECONDS`` URL fragment overrides it.
        """
        window = self.visualizer.window
        if isinstance(window, OfflineWindow):
            window.start_time = start_time
        elif start_time is not None:
            raise ValueError("start_time needs an offline window (the server writes its own page)")
        return self.visualizer.static_html()

    def write_html(self, path: str | os.PathLike, start_time: float | None = None) -> Path:
        """Write :meth:`static_html` atomically to ``path``; returns the path."""
        from .._atomic import atomic_write_text

        return atomic_write_text(path, self.static_html(start_time))

    def html_summary(self) -> dict[str, Any]:
        """What is in the scene (for notebooks and logs)."""
        names = [obj.name for obj in self.visual_model.geometryObjects]
        out: dict[str, Any] = {"geometries": names, "ghost": self.has_ghost}
        if self.animation is not None:
            out["animation"] = self.animation
        return out
