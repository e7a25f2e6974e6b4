"""A Meshcat server that listens on 127.0.0.1 only, run as a child process.

meshcat's own server (``meshcat-server``) reports 127.0.0.1 URLs but its web server listens
on every interface; :class:`LocalBridge` binds it to the loopback address. Run as
``python -m ffplan.viz.server``, it prints ``zmq_url=...`` and ``web_url=...`` like meshcat's,
and exits when its parent process is gone (so a killed ``ffplan replay`` leaves no server).
"""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

from meshcat.servers.zmqserver import ZMQWebSocketBridge

HOST = "127.0.0.1"


class LocalBridge(ZMQWebSocketBridge):
    """meshcat's ZMQ ↔ WebSocket bridge with its web server bound to 127.0.0.1."""

    def make_app(self) -> Any:
        """The tornado application, whose ``listen`` binds to the loopback address only."""
        app = super().make_app()
        listen = app.listen

        def listen_local(port: int, **kwargs: Any) -> Any:
            return listen(port, address=HOST, **kwargs)

        app.listen = listen_local
        return app


class ServerProcess:
    """The server as a child process; stopped by :meth:`stop` (or as a context manager)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-u", "-m", "ffplan.viz.server"],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True)
        assert self.proc.stdout is not None
        urls: dict[str, str] = {}
        while len(urls) < 2:
            line = self.proc.stdout.readline()
            if not line:
                self.stop()
                raise RuntimeError("the Meshcat server exited before it was ready")
            key, _, value = line.strip().partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]

    def stop(self) -> None:
        """Terminate the server and wait for it."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> ServerProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def main() -> None:
    """Serve until terminated, or until the process that started us is gone."""
    parent = os.getppid()
    bridge = LocalBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}")
    print(f"web_url={bridge.web_url}")

    def stop_if_orphaned() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()
        else:
            bridge.ioloop.call_later(1.0, stop_if_orphaned)

    bridge.ioloop.call_later(1.0, stop_if_orphaned)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":  # pragma: no cover
    main()
