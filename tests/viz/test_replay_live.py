"""``ffplan replay OUTDIR``: the live Meshcat server listens on 127.0.0.1 only and stops cleanly."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4/IPv6 addresses with a listening TCP socket on ``port`` (from /proc/net)."""
    found = set()
    for name in ("tcp", "tcp6"):
        table = Path(f"/proc/net/{name}")
        if not table.is_file():
            continue
        for line in table.read_text().splitlines()[1:]:
            fields = line.split()
            addr, port_hex = fields[1].rsplit(":", 1)
            if fields[3] == "0A" and int(port_hex, 16) == port:  # 0A: LISTEN
                found.add(addr)
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/net/tcp").is_file(), reason="needs Linux /proc/net")
def test_live_server_is_local_and_stops_on_ctrl_c(planar_run):
    # the default Ctrl-C even where the tests run as a background job of a shell without job
    # control (which would start the server with SIGINT ignored)
    proc = subprocess.Popen([sys.executable, "-m", "ffplan", "replay", str(planar_run)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        match = re.search(r"(http://([\d.]+):(\d+)/\S*)", line)
        assert match, f"no URL in {line!r}; stderr: {proc.stderr.read() if proc.stderr else ''}"
        url, host, port = match.group(1), match.group(2), int(match.group(3))
        assert host == "127.0.0.1"
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200 and b"MeshCat" in resp.read()
        # 0100007F is 127.0.0.1: nothing listens on 0.0.0.0 or another interface
        assert _listening_addresses(port) == {"0100007F"}
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        deadline = time.time() + 10
        while _listening_addresses(port) and time.time() < deadline:
            time.sleep(0.2)
        assert not _listening_addresses(port), "the Meshcat server outlived ffplan replay"
        with pytest.raises(urllib.error.URLError):
            urllib.request.urlopen(url, timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
