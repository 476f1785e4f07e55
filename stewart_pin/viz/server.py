"""A meshcat server on ports we choose, owned by its process id.

meshcat's own launcher (``meshcat.Visualizer()``) takes the first free port from 7000 up and
leaves a server behind when its parent is killed. :class:`MeshcatServer` starts
``python -m stewart_pin.viz.server`` instead: meshcat's ``ZMQWebSocketBridge`` bound to the zmq
URL and web port given (free localhost ports by default), in its own session (a Ctrl-C in the
terminal reaches only the parent, which then stops it), and watching its parent: when the
parent process is gone the server exits by itself (unless started detached). :meth:`stop`
terminates it by its process id and waits until it is gone.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from ..errors import StewartPinError
from ._deps import require_meshcat

__all__ = ["MeshcatServer", "process_alive", "main"]


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on ``host`` now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's process
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[-1].split()[0] != "Z"


class MeshcatServer:
    """A meshcat server subprocess (zmq commands in, the viewer page and websocket out).

    Args:
        host: Interface to bind (localhost by default).
        zmq_port, web_port: Ports; ``None`` picks free ones.
        watch_parent: Exit when this process dies (False leaves it running, detached).
        timeout: Seconds to wait for the server to report its URLs.

    Attributes:
        pid, zmq_url, web_url: Set once started.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        zmq_port: int | None = None,
        web_port: int | None = None,
        watch_parent: bool = True,
        timeout: float = 20.0,
    ) -> None:
        require_meshcat()
        self.host = host
        self.zmq_port = zmq_port or free_port(host)
        self.web_port = web_port or free_port(host)
        self.watch_parent = watch_parent
        self.timeout = timeout
        self.process: subprocess.Popen | None = None
        self.zmq_url = f"tcp://{host}:{self.zmq_port}"
        self.web_url = f"http://{host}:{self.web_port}/static/"

    @property
    def pid(self) -> int | None:
        return None if self.process is None else self.process.pid

    def start(self) -> MeshcatServer:
        """Start the subprocess and wait until it listens; returns self."""
        if self.process is not None:
            return self
        args = [
            sys.executable,
            "-u",
            "-m",
            "stewart_pin.viz.server",
            "--host",
            self.host,
            "--zmq-port",
            str(self.zmq_port),
            "--web-port",
            str(self.web_port),
        ]
        if self.watch_parent:
            args += ["--parent-pid", str(os.getpid())]
        self.process = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        deadline = time.monotonic() + self.timeout
        seen: list[str] = []
        assert self.process.stdout is not None
        while not any(line.startswith("web_url=") for line in seen):
            line = self.process.stdout.readline().decode("utf-8", "replace").strip()
            if line:
                seen.append(line)
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise StewartPinError(
                    f"the meshcat server did not start on {self.zmq_url} / {self.web_url} "
                    f"(output: {seen!r}); are the ports free?"
                )
        for line in seen:
            if line.startswith("zmq_url="):
                self.zmq_url = line.split("=", 1)[1]
            elif line.startswith("web_url="):
                self.web_url = line.split("=", 1)[1]
        self.process.stdout.close()
        return self

    def visualizer(self):
        """A ``meshcat.Visualizer`` connected to this server (commands time out after 30 s)."""
        import contextlib
        import io

        meshcat = require_meshcat()
        import zmq

        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            vis = meshcat.Visualizer(zmq_url=self.zmq_url)
        vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, 30000)
        vis.window.zmq_socket.setsockopt(zmq.LINGER, 0)
        return vis

    def stop(self, timeout: float = 5.0) -> None:
        """Terminate the server by its process id (SIGTERM, then SIGKILL) and reap it."""
        process = self.process
        if process is None:
            return
        if process.poll() is None:
            try:
                os.kill(process.pid, signal.SIGTERM)
                process.wait(timeout)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                process.wait(timeout)
            except ProcessLookupError:
                pass
        if process.stdout is not None and not process.stdout.closed:
            process.stdout.close()
        self.process = None

    def detach(self) -> int:
        """Forget the subprocess without stopping it (it keeps serving); returns its pid."""
        pid = self.pid
        if self.process is not None and self.process.stdout is not None:
            self.process.stdout.close()
        self.process = None
        return pid or 0

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def main(argv: list[str] | None = None) -> int:
    """``python -m stewart_pin.viz.server``: meshcat's bridge on the given ports."""
    parser = argparse.ArgumentParser(description="meshcat server on chosen ports")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--zmq-port", type=int, required=True)
    parser.add_argument("--web-port", type=int, required=True)
    parser.add_argument("--parent-pid", type=int, help="exit when this process is gone")
    args = parser.parse_args(argv)

    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        """meshcat's bridge with its web server bound to ``host`` only (not all interfaces)."""

        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=self.host, **kwargs)
            return app

    bridge = Bridge(
        zmq_url=f"tcp://{args.host}:{args.zmq_port}", host=args.host, port=args.web_port
    )
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # SIGTERM keeps its default action (the process ends at once: it holds no files).
    if args.parent_pid:
        import tornado.ioloop

        def check_parent() -> None:
            if not process_alive(args.parent_pid) or os.getppid() != args.parent_pid:
                bridge.ioloop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, 500).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
