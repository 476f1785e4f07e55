"""The view's entry points: a standalone page, a live server, and ``stewart-pin view``."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser from PyPI
    import tomli as tomllib  # type: ignore[no-redef]

from ..errors import ParameterError, ResultsError, StewartPinError
from ..model import StewartModel
from ._deps import require_meshcat
from .scene import AnimationInfo, StewartScene
from .server import MeshcatServer

__all__ = ["build_scene", "write_view_html", "serve_view", "view_command"]


def model_for_results(results) -> StewartModel:
    """The plant's model of a run (its ``run.toml``), or the paper's platform for ``None``."""
    if results is None:
        return StewartModel()
    from ..simulation import RunSpec

    try:
        spec = RunSpec.from_dict(tomllib.loads(results.spec_toml))
    except (tomllib.TOMLDecodeError, ParameterError) as error:
        raise ResultsError(
            f"{results.directory}/run.toml is not a valid run spec: {error}"
        ) from None
    return StewartModel(spec.platform.with_payload(spec.plant_payload))


def build_scene(
    results_dir: str | os.PathLike | None = None,
    fps: float = 25.0,
    magnify: float = 100.0,
    visualizer=None,
) -> StewartScene:
    """A scene with a run's animation (or the neutral pose when ``results_dir`` is None)."""
    require_meshcat()
    results = None
    if results_dir is not None:
        from ..simulation.results import load_results

        results = load_results(results_dir)
    scene = StewartScene(model_for_results(results), visualizer)
    if results is None:
        scene.show_pose()
    else:
        if len(results.series["time"]) == 0:
            raise ResultsError(f"{results.directory}: the run holds no samples to show")
        scene.animate(results.series, fps=fps, magnify=magnify)
    return scene


@dataclass(frozen=True)
class PageInfo:
    """What :func:`write_view_html` wrote."""

    path: Path
    bytes: int
    animation: AnimationInfo | None


def write_view_html(
    path: str | os.PathLike,
    results_dir: str | os.PathLike | None = None,
    fps: float = 25.0,
    magnify: float = 100.0,
    start_time: float | None = None,
) -> PageInfo:
    """Write the standalone page (no server needed to open it), atomically.

    Args:
        path: The HTML file to write.
        results_dir: A run to animate; None shows the neutral pose.
        fps: Animation frame rate (the series is subsampled to it).
        magnify: Magnification of the residual in the payload ghost.
        start_time: Open the page paused at this time from the run's start [s] (None: play);
            a ``#t=SECONDS`` fragment in the page's URL overrides it.
    """
    scene = build_scene(results_dir, fps=fps, magnify=magnify)
    out = scene.write_html(path, start_time=start_time)
    os.chmod(out, 0o644)  # a page to share, not a secret (the atomic writer makes it 0600)
    return PageInfo(Path(out), out.stat().st_size, scene.animation)


def serve_view(
    results_dir: str | os.PathLike | None = None,
    fps: float = 25.0,
    magnify: float = 100.0,
    watch_parent: bool = True,
    server: MeshcatServer | None = None,
) -> tuple[MeshcatServer, StewartScene]:
    """Start a meshcat server (free localhost ports) and draw the view on it.

    Returns the server (stop it with ``server.stop()``) and the scene. The server is stopped
    again if drawing fails.
    """
    server = (server or MeshcatServer(watch_parent=watch_parent)).start()
    try:
        scene = build_scene(results_dir, fps=fps, magnify=magnify, visualizer=server.visualizer())
    except BaseException:
        server.stop()
        raise
    return server, scene


def _describe(scene: StewartScene) -> str:
    info = scene.animation
    if info is None:
        return "neutral pose"
    return (
        f"{info.frames} frames at {info.fps:g} fps over {info.duration:.3g} s; "
        f"ghost at x{info.magnify:g} (peak residual {info.peak_residual_mm:.3g} mm)"
    )


def view_command(args: Any) -> int:
    """``stewart-pin view [RESULTS] [--html FILE] [--magnify M] [--fps F] [--no-wait]``."""
    require_meshcat()
    results = getattr(args, "results", None)
    fps = float(getattr(args, "fps", 25.0))
    magnify = float(getattr(args, "magnify", 100.0))
    html = getattr(args, "html", None)
    if html is not None:
        page = write_view_html(
            html, results, fps=fps, magnify=magnify, start_time=getattr(args, "time", None)
        )
        what = "neutral pose" if page.animation is None else f"{page.animation.frames} frames"
        print(f"wrote {page.path} ({page.bytes / 1e6:.1f} MB, {what})", file=sys.stderr)
        print(page.path)
        return 0
    no_wait = bool(getattr(args, "no_wait", False))
    server, scene = serve_view(results, fps=fps, magnify=magnify, watch_parent=not no_wait)
    print(f"view: {_describe(scene)}; meshcat server pid {server.pid}", file=sys.stderr)
    print(server.web_url, flush=True)
    if no_wait:
        pid = server.detach()
        print(f"meshcat server pid {pid}; stop it with: kill {pid}", file=sys.stderr)
        return 0
    try:  # (the message inside: a Ctrl-C right after it is still caught here)
        print("serving; press Ctrl-C to stop", file=sys.stderr, flush=True)
        while server.process is not None and server.process.poll() is None:
            time.sleep(0.5)
        raise StewartPinError("the meshcat server stopped unexpectedly")
    except KeyboardInterrupt:
        print("stopping the meshcat server", file=sys.stderr)
        return 0
    finally:
        server.stop()
