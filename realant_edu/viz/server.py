"""meshcat's server, bound to loopback only, in its own process.

meshcat 0.3.2's ``meshcat-server`` binds its ZeroMQ port on 127.0.0.1 but its web and
websocket port on ALL interfaces (0.0.0.0 and ::), so in a classroom anyone on the network
could open a student's viewer. This launcher runs the same server (meshcat's own
``ZMQWebSocketBridge``) with the web port on 127.0.0.1 too. Ports are found the way meshcat
finds them: the first free one from 6000 (ZeroMQ) and 7000 (web), so parallel viewers and
test runs never clash.

Run directly: ``python -m realant_edu.viz.server`` prints ``zmq_url=...`` and ``web_url=...``.
"""

from __future__ import annotations

import atexit
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LOOPBACK = "127.0.0.1"
START_TIMEOUT_S = 20.0


def start_server() -> tuple[subprocess.Popen, str, str]:
    """Start the loopback meshcat server; return (process, zmq_url, web_url).

    The process lives in its own session (a notebook's interrupt does not kill it) and is
    killed when this Python process exits.
    """
    errlog = tempfile.TemporaryFile()
    # run as a script, not "-m realant_edu.viz.server": importing the package would load gymnasium
    proc = subprocess.Popen([sys.executable, "-u", str(Path(__file__).resolve())], stdout=subprocess.PIPE,
                            stderr=errlog, stdin=subprocess.DEVNULL, start_new_session=True)
    urls: dict[str, str] = {}
    deadline = time.monotonic() + START_TIMEOUT_S
    assert proc.stdout is not None
    while len(urls) < 2:
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if "=" in line:
            key, value = line.split("=", 1)
            urls[key] = value
        if (not line and proc.poll() is not None) or time.monotonic() > deadline:
            proc.kill()
            errlog.seek(0)
            tail = errlog.read().decode("utf-8", "replace")[-2000:]
            raise RuntimeError(f"the meshcat server did not start (exit {proc.poll()}): {tail}")
    proc.stdout.close()  # nothing more comes on stdout; stderr goes to an unnamed temp file

    def _stop(p: subprocess.Popen = proc) -> None:
        if p.poll() is None:
            p.kill()
            p.wait()

    atexit.register(_stop)
    return proc, urls["zmq_url"], urls["web_url"]


def main() -> None:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge with its web server listening on ``self.host`` (loopback) only."""

        def make_app(self):  # type: ignore[no-untyped-def]
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=self.host, **kw)  # type: ignore[method-assign]
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
