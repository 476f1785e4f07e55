"""The browser view, for real: a headless Chromium renders the standalone page, a live meshcat
server answers over HTTP and is stopped by its process id, and without meshcat the command
line says how to get it while the rest works.

The run shown is synthetic (written with :class:`ResultsWriter`), so that these tests do not
depend on the controllers: the ship rolls +-0.2 rad and heaves, the platform compensates in
the ship, and the platform's world pose carries a known residual of ~0.1 mm.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.simulation import SERIES, ResultsWriter, RunSpec
from stewart_pin.states import rotation_from_rpy, rpy_from_rotation
from stewart_pin.viz import browser, meshcat_available
from stewart_pin.viz.scene import (
    StewartScene,
    desired_poses,
    frame_indices,
    ghost_pose,
    world_poses,
)
from stewart_pin.viz.server import MeshcatServer, process_alive
from stewart_pin.viz.view import serve_view, write_view_html

requires_meshcat = pytest.mark.skipif(
    not meshcat_available(), reason="the viz extra (meshcat) is not installed"
)

DURATION = 2.0
RATE = 100.0
HEIGHT = 1.203


def _residual(t: float) -> np.ndarray:
    """A residual of ~0.1 mm and ~1e-5 rad, varying in time."""
    return np.array([1e-4, -0.8e-4, 0.5e-4, 1e-5, -1e-5, 0.5e-5]) * np.sin(2 * np.pi * t / 1.3)


def _ship_rpy(t: float) -> np.ndarray:
    return np.array([0.2 * np.sin(2 * np.pi * t / DURATION), 0.05 * np.sin(np.pi * t), 0.0])


def write_synthetic_run(directory: Path) -> Path:
    """A complete results directory: rolling ship, compensating platform, known residual."""
    spec = RunSpec(name="synthetic", duration=DURATION, output_rate=RATE, transient=0.5)
    writer = ResultsWriter(directory, spec.to_toml_string())
    desired = pin.SE3(np.eye(3), np.array([0.0, 0.0, -HEIGHT]))
    for t in np.arange(0.0, DURATION + 1e-9, 1.0 / RATE):
        ship = pin.SE3(rotation_from_rpy(*_ship_rpy(t)), np.array([0.0, 0.0, 0.1 * np.sin(t)]))
        r = _residual(t)
        world = pin.SE3(desired.rotation @ rotation_from_rpy(*r[3:]), desired.translation + r[:3])
        platform = ship.actInv(world)
        sample = {name: np.zeros(width) if width else 0.0 for name, (width, _, _) in SERIES.items()}
        sample["time"] = t
        sample["ship_pose"] = np.concatenate([ship.translation, _ship_rpy(t)])
        sample["platform_pose_in_ship"] = np.concatenate(
            [platform.translation, rpy_from_rotation(platform.rotation)]
        )
        sample["residual"] = r
        writer.append(sample)
    writer.close({}, [], "complete")
    return directory


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    return write_synthetic_run(tmp_path_factory.mktemp("view") / "run")


@pytest.fixture(scope="module")
def series(run_dir):
    from stewart_pin.simulation import load_results

    return load_results(run_dir).series


# ---------------------------------------------------------------------- the scene's numbers
def test_frame_indices_subsample_to_fps_and_keep_the_ends():
    time_ = np.arange(0.0, 2.0 + 1e-9, 0.002)
    idx = frame_indices(time_, 25.0)
    assert idx[0] == 0 and idx[-1] == len(time_) - 1
    assert len(idx) == 51
    assert np.allclose(np.diff(time_[idx]), 0.04)
    # A rate above the samples' repeats nothing.
    assert len(frame_indices(time_[:10], 1e4)) == 10


def test_ghost_is_the_desired_pose_plus_the_magnified_residual(series):
    for i in (0, 37, 150):
        desired = desired_poses(series, i)
        assert np.allclose(desired.translation, [0.0, 0.0, -HEIGHT], atol=1e-12)
        assert np.allclose(desired.rotation, np.eye(3), atol=1e-12)
        ship, platform = world_poses(series, i)
        actual = ship * platform
        # magnify 1: the ghost is the platform itself
        assert ghost_pose(desired, series["residual"][i], 1.0).isApprox(actual, 1e-10)
        ghost = ghost_pose(desired, series["residual"][i], 100.0)
        assert np.allclose(
            ghost.translation - desired.translation, 100 * series["residual"][i][:3], atol=1e-12
        )


@requires_meshcat
def test_the_animation_is_in_the_inertial_frame(series):
    """The payload stays put (to the residual) while the deck rolls by 0.2 rad."""
    scene = StewartScene()
    info = scene.animate(series, fps=10.0, magnify=100.0)
    assert info.frames == 21 and info.duration == pytest.approx(DURATION)
    assert info.peak_residual_mm == pytest.approx(0.1, rel=0.05)
    import umsgpack

    commands = [umsgpack.unpackb(c) for c in scene.visualizer.window.commands()]
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert "/meshcat/stewart/ghost" in clips
    assert "/meshcat/stewart/platform/visuals/leg1_rod_0" in clips
    assert all(len(t["keys"]) == 21 for c in clips.values() for t in c["tracks"])
    upright = [
        c for c in commands if c["type"] == "set_transform" and c["path"] == "/meshcat/stewart"
    ]
    assert np.allclose(np.reshape(upright[0]["matrix"], (4, 4)).T, np.diag([1, -1, -1, 1]))
    model = scene.model
    data = model.model.createData()
    payload_id = scene.visual_model.getGeometryId(scene._payload.name)
    deck_id = scene.visual_model.getGeometryId("ship_0")
    gdata = pin.GeometryData(scene.visual_model)
    payload, deck = [], []
    for i in frame_indices(series["time"], 10.0):
        ship, platform = world_poses(series, int(i))
        pin.forwardKinematics(model.model, data, model.configuration(platform, ship))
        pin.updateGeometryPlacements(model.model, data, scene.visual_model, gdata)
        payload.append(gdata.oMg[payload_id].translation.copy())
        deck.append(rpy_from_rotation(gdata.oMg[deck_id].rotation)[0])
    assert np.ptp(np.array(payload), axis=0).max() < 3e-4
    assert np.ptp(deck) > 0.35


# ---------------------------------------------------------------------- the page in Chromium
def _image(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def _platform_pixels(img: np.ndarray) -> int:
    """Pixels of the orange plate / yellow payload (the empty scene is blue, grey and white)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.count_nonzero((r > 150) & (r - b > 90) & (g > 60)))


@requires_meshcat
@pytest.mark.browser
def test_standalone_page_renders_the_platform_and_moves_in_chromium(run_dir, tmp_path):
    if browser.find_chromium() is None:
        pytest.skip("chromium not found (apt-get install chromium; or set $CHROMIUM)")
    early = write_view_html(tmp_path / "early.html", run_dir, fps=25, start_time=0.0)
    late = write_view_html(tmp_path / "late.html", run_dir, fps=25, start_time=0.5)
    assert early.animation.frames == 51
    shots = {}
    for name, page, fragment in [
        ("early", early.path, ""),
        ("late", late.path, ""),
        ("late_by_fragment", early.path, "t=0.5"),
    ]:
        shots[name] = _image(browser.screenshot(page, tmp_path / f"{name}.png", fragment=fragment))
    stats = {
        name: {"std": float(img.std()), "platform_px": _platform_pixels(img)}
        for name, img in shots.items()
    }
    changed = np.abs(shots["early"] - shots["late"]).sum(axis=-1) > 30
    same = np.abs(shots["late"] - shots["late_by_fragment"]).sum(axis=-1) > 30
    stats["changed_fraction"] = float(changed.mean())
    stats["fragment_vs_start_time_fraction"] = float(same.mean())
    print(json.dumps(stats))
    for name in ("early", "late", "late_by_fragment"):
        assert shots[name].shape == (600, 800, 3)
        assert stats[name]["std"] > 20.0, "the screenshot is blank"
        assert stats[name]["platform_px"] > 2000, "the platform is not drawn"
    # t = 0: the ship is level; t = 0.5 s: rolled 0.2 rad. The deck and legs move on screen.
    assert stats["changed_fraction"] > 0.01
    # The page's start time and the URL fragment show the same frame.
    assert stats["fragment_vs_start_time_fraction"] < 0.002


# ---------------------------------------------------------------------- the live server
def _get(url: str) -> tuple[int, bytes]:
    with urllib.request.urlopen(url, timeout=10) as response:
        return response.status, response.read()


def _wait_gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not process_alive(pid):
            return True
        time.sleep(0.05)
    return not process_alive(pid)


@requires_meshcat
def test_live_server_on_a_free_port_answers_and_stops_by_pid(run_dir):
    server = MeshcatServer()
    assert server.zmq_port != server.web_port
    server, scene = serve_view(run_dir, fps=10.0, server=server)
    pid = server.pid
    try:
        assert process_alive(pid)
        assert server.web_url == f"http://127.0.0.1:{server.web_port}/static/"
        status, body = _get(server.web_url)
        assert status == 200 and b"meshcat" in body.lower()
        status, body = _get(server.web_url + "main.min.js")
        assert status == 200 and len(body) > 100_000
        # The server holds the scene: its own static page carries the animation.
        page = scene.visualizer.static_html()
        assert len(page) > len(body) and scene.animation.frames == 21
    finally:
        os.kill(pid, signal.SIGTERM)
        server.stop()
    assert _wait_gone(pid), f"meshcat server {pid} still running"


@requires_meshcat
def test_server_exits_when_its_parent_is_killed():
    """meshcat's own server outlives a killed parent; ours watches its parent's pid."""
    code = (
        "import time; from stewart_pin.viz.server import MeshcatServer;"
        "s = MeshcatServer().start(); print(s.pid, flush=True); time.sleep(120)"
    )
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    server_pid = None
    try:
        assert parent.stdout is not None
        server_pid = int(parent.stdout.readline())
        assert process_alive(server_pid)
        parent.kill()
        parent.wait(10)
        assert _wait_gone(server_pid, timeout=10), "the orphaned server kept running"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
        if server_pid and process_alive(server_pid):
            os.kill(server_pid, signal.SIGKILL)


def _cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "stewart_pin.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _server_pid(stderr_line: str) -> int:
    return int(stderr_line.rsplit("meshcat server pid", 1)[1].split()[0].strip(";"))


@requires_meshcat
def test_cli_serves_until_ctrl_c_then_stops_its_server(run_dir):
    cli = _cli("view", str(run_dir), "--fps", "10")
    server_pid = None
    try:
        assert cli.stderr is not None and cli.stdout is not None
        line = cli.stderr.readline()
        assert "meshcat server pid" in line, line
        server_pid = _server_pid(line)
        url = cli.stdout.readline().strip()
        assert _get(url)[0] == 200
        assert "Ctrl-C" in cli.stderr.readline()
        cli.send_signal(signal.SIGINT)
        assert cli.wait(20) == 0
        assert _wait_gone(server_pid), f"the CLI left its server {server_pid} running"
    finally:
        if cli.poll() is None:
            cli.kill()
            cli.wait()
        if server_pid and process_alive(server_pid):
            os.kill(server_pid, signal.SIGKILL)


@requires_meshcat
def test_cli_no_wait_leaves_a_server_it_names_and_html_needs_none(run_dir, tmp_path):
    cli = _cli("view", "--no-wait")
    out, err = cli.communicate(timeout=60)
    assert cli.returncode == 0, err
    pid = _server_pid(err)
    try:
        assert _get(out.strip().splitlines()[-1])[0] == 200
    finally:
        os.kill(pid, signal.SIGTERM)
    assert _wait_gone(pid)
    page = tmp_path / "neutral.html"
    cli = _cli("view", "--html", str(page))
    out, err = cli.communicate(timeout=60)
    assert cli.returncode == 0, err
    assert out.strip() == str(page) and page.stat().st_size > 500_000


# ---------------------------------------------------------------------- without meshcat
_NO_MESHCAT = "import sys; sys.modules['meshcat'] = None; "


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_without_meshcat_view_exits_2_with_the_install_hint_and_the_rest_works(tmp_path):
    view = _python(_NO_MESHCAT + "from stewart_pin.cli import main; sys.exit(main(['view']))")
    assert view.returncode == 2, view.stderr
    assert "pip install 'stewart-pin[viz]'" in view.stderr
    assert "Traceback" not in view.stderr
    html = _python(
        _NO_MESHCAT
        + f"from stewart_pin.cli import main; sys.exit(main(['view', '--html', r'{tmp_path}/x']))"
    )
    assert html.returncode == 2 and "meshcat" in html.stderr
    params = _python(_NO_MESHCAT + "from stewart_pin.cli import main; sys.exit(main(['params']))")
    assert params.returncode == 0, params.stderr
    assert params.stdout.strip()
    api = _python(
        _NO_MESHCAT
        + "import stewart_pin, stewart_pin.viz as v; from stewart_pin.model import StewartModel;"
        "from stewart_pin.errors import OptionalDependencyError as E;\n"
        "StewartModel().configuration(StewartModel().neutral_pose())\n"
        "assert not v.meshcat_available()\n"
        "try:\n    v.StewartScene()\nexcept E as e:\n    print('raised', e)"
    )
    assert api.returncode == 0, api.stderr
    assert "raised" in api.stdout and "stewart-pin[viz]" in api.stdout


def test_importing_the_view_does_not_import_meshcat():
    probe = _python(
        "import sys, stewart_pin.viz, stewart_pin.viz.scene, stewart_pin.viz.view; "
        "print('meshcat' in sys.modules)"
    )
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "False"
