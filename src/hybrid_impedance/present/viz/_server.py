"""A meshcat server (zmq + web/websocket) bound to 127.0.0.1, started and stopped by us.

``meshcat.Visualizer()`` starts meshcat 0.3.2's server, whose web port listens on *all*
interfaces (tornado's ``listen(port)`` without an address), whose ports are found by scanning
from 6000/7000, and which is only killed by an ``atexit`` hook. :class:`MeshcatServer` runs the
same ``ZMQWebSocketBridge`` in a child process with the web socket bound to ``host`` (127.0.0.1
unless asked otherwise) and zmq always on 127.0.0.1, on free ports, with zmq time-outs so that no
call blocks for ever, and kills the child's process group on :meth:`close`; the child also exits
by itself once its parent is gone.
"""

from __future__ import annotations

import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import time
from typing import IO

import meshcat
import zmq
from meshcat.visualizer import ViewerWindow

__all__ = ["MeshcatServer"]

_CHILD = r"""
import os, sys, threading, time
import tornado.web

host, parent = sys.argv[3], os.getppid()
_listen = tornado.web.Application.listen
tornado.web.Application.listen = lambda self, port, address="", **kw: _listen(
    self, port, address=host, **kw)

def _orphan_watch():
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(0)

threading.Thread(target=_orphan_watch, daemon=True).start()
from meshcat.servers.zmqserver import ZMQWebSocketBridge
bridge = ZMQWebSocketBridge(zmq_url=sys.argv[1], host=host, port=int(sys.argv[2]))
print("web_url=" + bridge.web_url, flush=True)
bridge.run()
"""


def _free_ports(count: int) -> list[int]:
    """``count`` distinct free TCP ports on 127.0.0.1 (all held open while they are picked, so
    the system cannot hand out the same one twice)."""
    sockets = [socket.socket() for _ in range(count)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


class _Window(ViewerWindow):
    """meshcat's window on an already running server, with send/receive time-outs."""

    def __init__(self, zmq_url: str, web_url: str, timeout_ms: int) -> None:
        self.server_proc, self.zmq_url, self.web_url = None, zmq_url, web_url
        self.timeout_ms = timeout_ms
        self.connect_zmq()

    def connect_zmq(self) -> None:
        self.zmq_socket = self.context.socket(zmq.REQ)
        for option in (zmq.RCVTIMEO, zmq.SNDTIMEO):
            self.zmq_socket.setsockopt(option, self.timeout_ms)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.connect(self.zmq_url)

    def close(self) -> None:
        self.zmq_socket.close(0)


class MeshcatServer:
    """A local meshcat server and a :class:`meshcat.Visualizer` connected to it.

    Parameters
    ----------
    host
        Address the web page and websocket listen on. The default 127.0.0.1 keeps the viewer
        on this machine; ``"0.0.0.0"`` would expose it to the network.
    timeout
        Longest wait for the server to start and for any one command, s.

    Attributes
    ----------
    visualizer : the connected ``meshcat.Visualizer``.
    url : the page to open in a browser (``http://host:port/static/``).
    zmq_url : the server's command socket.
    process : the server's child process.
    """

    def __init__(self, host: str = "127.0.0.1", timeout: float = 10.0,
                 attempts: int = 3) -> None:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [os.path.dirname(os.path.dirname(meshcat.__file__)), os.environ.get("PYTHONPATH", "")]))
        for attempt in range(attempts):      # a port picked free may be taken before it is bound
            zmq_port, web_port = _free_ports(2)
            self.zmq_url = f"tcp://127.0.0.1:{zmq_port}"
            self._log = tempfile.TemporaryFile()
            self.process = subprocess.Popen(
                [sys.executable, "-u", "-c", _CHILD, self.zmq_url, str(web_port), host],
                stdout=subprocess.PIPE, stderr=self._log, env=env, start_new_session=True)
            try:
                self.url = self._read_url(timeout)
                self.visualizer = meshcat.Visualizer(
                    window=_Window(self.zmq_url, self.url, round(timeout * 1000)))
                return
            except RuntimeError:
                self._stop()
                if attempt == attempts - 1:
                    raise
            except BaseException:
                self._stop()
                raise

    def _read_url(self, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        text = b""
        stdout = self._stdout
        with selectors.DefaultSelector() as sel:
            sel.register(stdout, selectors.EVENT_READ)
            while time.monotonic() < deadline:
                if self.process.poll() is not None:
                    self._log.seek(0)
                    tail = self._log.read().decode(errors="replace").strip().splitlines()[-3:]
                    raise RuntimeError(f"the meshcat server exited with code "
                                       f"{self.process.returncode} while starting: "
                                       + " | ".join(tail))
                if sel.select(timeout=0.1):
                    text += os.read(stdout.fileno(), 4096)
                    for line in text.decode().splitlines():
                        if line.startswith("web_url="):
                            return line.split("=", 1)[1]
        raise TimeoutError(f"the meshcat server did not start within {timeout:g} s")

    def _stop(self) -> None:
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGTERM)
                self.process.wait(timeout=3)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=3)
        self._stdout.close()
        self._log.close()

    @property
    def _stdout(self) -> IO[bytes]:
        """The server's standard output (it is started with ``stdout=PIPE``)."""
        assert self.process.stdout is not None
        return self.process.stdout

    def close(self) -> None:
        """Disconnect and stop the server (idempotent)."""
        if hasattr(self, "visualizer"):
            self.visualizer.window.close()
        self._stop()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
