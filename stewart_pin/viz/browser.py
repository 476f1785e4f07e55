"""Screenshots of a page in headless Chromium (for tests and notebooks; never needed to view).

Debian's ``chromium`` package (``apt-get install chromium``) renders the page's WebGL in
software (SwiftShader) with the flags of :data:`CHROMIUM_FLAGS`; ``--virtual-time-budget``
lets the page's scripts and first frames run before the screenshot is taken.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

__all__ = ["find_chromium", "screenshot"]

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium executable (``$CHROMIUM`` first), or None."""
    override = os.environ.get("CHROMIUM")
    if override:
        return shutil.which(override) or (override if Path(override).exists() else None)
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    target: str | os.PathLike,
    out: str | os.PathLike,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 5000,
    timeout: float = 60.0,
    fragment: str = "",
    chromium: str | None = None,
) -> Path:
    """Screenshot a URL or a local HTML file into the PNG ``out``; returns its path.

    Args:
        target: ``http(s)://`` / ``file://`` URL, or a path to an HTML file.
        out: The PNG file to write.
        size: Window width and height [px].
        budget_ms: Chromium's ``--virtual-time-budget`` [ms].
        timeout: Wall-clock limit on Chromium [s].
        fragment: Appended to a file's URL after ``#`` (e.g. ``t=2.5`` for the view's time).
        chromium: The Chromium executable (default: the first found on the PATH).

    Raises:
        FileNotFoundError: no Chromium found.
        RuntimeError: Chromium failed or wrote no image.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise FileNotFoundError("no chromium executable found (apt-get install chromium)")
    text = str(target)
    if "://" in text:
        url = text
    else:
        url = Path(text).resolve().as_uri()
    if fragment:
        url += "#" + fragment
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        out.unlink()
    with tempfile.TemporaryDirectory(prefix="stewart-chromium-") as profile:
        args = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={out}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(budget_ms)}",
            url,
        ]
        # Its own session, so that a hung browser and its helpers go with one killpg.
        process = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            _, stderr = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            raise RuntimeError(f"chromium took more than {timeout} s on {url}") from None
    if process.returncode != 0 or not out.exists():
        raise RuntimeError(
            f"chromium failed (exit {process.returncode}) on {url}: {stderr[-2000:]}"
        )
    return out
