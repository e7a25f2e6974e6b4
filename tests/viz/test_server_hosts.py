"""The live replay server answers pages on 127.0.0.1 / localhost only (DNS rebinding)."""

from __future__ import annotations

import base64
import http.client
import os
from urllib.parse import urlsplit

import pytest

from ffplan.viz.server import ServerProcess, is_local_request


@pytest.mark.parametrize("host, origin, ok", [
    ("127.0.0.1:7000", None, True),
    ("localhost:7000", "http://localhost:7000", True),
    ("LOCALHOST:7000", "http://127.0.0.1:7000", True),
    ("evil.example:7000", None, False),
    ("evil.example:7000", "http://evil.example:7000", False),
    ("127.0.0.1:7000", "http://evil.example:7000", False),
    ("127.0.0.1.evil.example:7000", None, False),
    (None, None, False),
    ("", "null", False),
])
def test_is_local_request(host: str | None, origin: str | None, ok: bool) -> None:
    assert is_local_request(host, origin) is ok


def _status(port: int, path: str, headers: dict[str, str]) -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest("GET", path, skip_host=True)
        for key, value in headers.items():
            conn.putheader(key, value)
        conn.endheaders()
        return conn.getresponse().status
    finally:
        conn.close()


@pytest.mark.slow
def test_the_server_refuses_foreign_hosts_and_origins() -> None:
    upgrade = {"Connection": "Upgrade", "Upgrade": "websocket", "Sec-WebSocket-Version": "13",
               "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode()}
    with ServerProcess() as server:
        port = int(urlsplit(server.web_url).port or 0)
        local = f"127.0.0.1:{port}"
        assert _status(port, "/static/", {"Host": local}) == 200
        assert _status(port, "/static/", {"Host": f"evil.example:{port}"}) == 403
        assert _status(port, "/static/", {"Host": local, "Origin": "http://evil.example"}) == 403
        assert _status(port, "/", {"Host": local, "Origin": f"http://{local}", **upgrade}) == 101
        assert _status(port, "/", {"Host": f"evil.example:{port}",
                                   "Origin": f"http://evil.example:{port}", **upgrade}) == 403
