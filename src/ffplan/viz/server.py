"""A Meshcat server that listens on 127.0.0.1 only, run as a child process.

meshcat's own server (``meshcat-server``) reports 127.0.0.1 URLs but its web server listens
on every interface; :class:`LocalBridge` binds it to the loopback address, and answers only
requests whose Host (and Origin, when the browser sends one) is 127.0.0.1 or localhost: a
page elsewhere whose DNS name is rebound to 127.0.0.1 gets 403 and cannot read the scene. Run as
``python -m ffplan.viz.server``, it prints ``zmq_url=...`` and ``web_url=...`` like meshcat's,
and exits when its parent process is gone (so a killed ``ffplan replay`` leaves no server).
"""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any
from urllib.parse import urlsplit

import tornado.web
from meshcat.servers.zmqserver import (
    VIEWER_HTML,
    VIEWER_ROOT,
    StaticFileHandlerNoCache,
    WebSocketHandler,
    ZMQWebSocketBridge,
)

HOST = "127.0.0.1"
#: host names a request may carry in its Host and Origin headers
LOCAL_NAMES = frozenset({"127.0.0.1", "localhost"})


def _hostname(netloc: str) -> str:
    """The host of ``host[:port]`` (IPv6 brackets kept), lower case."""
    return (urlsplit(f"//{netloc}").hostname or "").lower()


def is_local_request(host: str | None, origin: str | None) -> bool:
    """Whether a request's Host header (and Origin header, if any) name this machine."""
    if not host or _hostname(host) not in LOCAL_NAMES:
        return False
    return origin is None or (urlsplit(origin).hostname or "").lower() in LOCAL_NAMES


class _LocalOnly(tornado.web.RequestHandler):
    """Refuses (403) requests that do not come from a page on 127.0.0.1 / localhost."""

    def prepare(self) -> None:
        """Check Host and Origin before the handler runs."""
        if not is_local_request(self.request.headers.get("Host"),
                                self.request.headers.get("Origin")):
            raise tornado.web.HTTPError(403, "only pages on 127.0.0.1 or localhost")


class _LocalStatic(_LocalOnly, StaticFileHandlerNoCache):
    pass


class _LocalWebSocket(_LocalOnly, WebSocketHandler):
    def check_origin(self, origin: str) -> bool:
        return is_local_request(self.request.headers.get("Host"), origin)


class LocalBridge(ZMQWebSocketBridge):
    """meshcat's ZMQ ↔ WebSocket bridge on 127.0.0.1, for local pages only."""

    def make_app(self) -> Any:
        """The tornado application: loopback only, Host and Origin checked."""
        app = tornado.web.Application([
            (r"/static/(.*)", _LocalStatic, {"path": VIEWER_ROOT,
                                             "default_filename": VIEWER_HTML}),
            (r"/", _LocalWebSocket, {"bridge": self}),
        ])
        listen = app.listen

        def listen_local(port: int, **kwargs: Any) -> Any:
            return listen(port, address=HOST, **kwargs)

        app.listen = listen_local  # type: ignore[method-assign,assignment]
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
