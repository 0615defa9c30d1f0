"""The meshcat server process of :class:`orthoglide_pin.viewer.MeshcatServer`.

Run as ``python -m orthoglide_pin.meshcat_server``: meshcat's own ZMQ/web bridge, with
the web server bound to 127.0.0.1 only (meshcat 0.3.2 listens on every interface while
printing a 127.0.0.1 URL). It prints ``zmq_url=...`` and ``web_url=...`` like meshcat's
server. Imports nothing of the package: it starts in a fraction of a second.
"""

from __future__ import annotations

import argparse
import signal
import sys

#: Interface the web and ZMQ servers listen on unless asked otherwise.
DEFAULT_HOST = "127.0.0.1"


def main(argv: list[str] | None = None) -> int:
    """Serve until killed (the parent terminates this process)."""
    parser = argparse.ArgumentParser(description="meshcat server bound to one interface")
    parser.add_argument("--host", default=DEFAULT_HOST, help=f"interface to listen on (default {DEFAULT_HOST})")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # no KeyboardInterrupt traceback: just stop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LocalBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=args.host, **kwargs)
            return app

    bridge = LocalBridge(host=args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    bridge.run()
    return 0


if __name__ == "__main__":  # pragma: no cover - a child process
    sys.exit(main())
