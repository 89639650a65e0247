"""The meshcat server the viewer talks to, bound to 127.0.0.1, started and stopped as a process.

meshcat 0.3.2's own web server listens on every interface (its tornado app is started with a port
and no address), so :func:`serve` runs meshcat's ZMQ/websocket bridge with that one call bound to
the requested host. :func:`start_server` runs it in a child process of its own session and reads
its two addresses within a timeout (never blocking on a silent server); :func:`stop_server`
stops it. A server whose parent is gone stops itself. The scene itself is :mod:`irb140.viz`'s.
"""

from __future__ import annotations

import contextlib
import os
import re
import select
import subprocess
import sys
import time

LOOPBACK = "127.0.0.1"


def serve(host: str = LOOPBACK):
    """Run meshcat's ZMQ/websocket bridge with *both* its listeners on ``host`` (blocks).

    Prints ``zmq_url=...`` and ``web_url=...`` like meshcat's own server, for the parent to read.

    Parameters
    ----------
    host : str
        The address both listeners bind (loopback unless asked).

    Returns
    -------
    None
        It runs until stopped.

    Examples
    --------
    Not run here (it blocks); :func:`start_server` runs it in a child process.
    """
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class BoundBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **options: listen(port, address=self.host, **options)
            return app

    import tornado.ioloop

    bridge = BoundBridge(host=host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    parent = os.getppid()

    def stop_if_orphaned():  # the process that started us is gone: nobody will stop us
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(stop_if_orphaned, 1000).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


class ViewerError(RuntimeError):
    """The meshcat server could not be started (the message says why and what to do).

    Examples
    --------
    >>> issubclass(ViewerError, RuntimeError)
    True
    """


def start_server(host: str = LOOPBACK, timeout: float = 30.0, command=None):
    """Start :func:`serve` in a child process.

    The wait for the server's two URLs is bounded by ``timeout`` seconds even when the server
    prints nothing at all (the reads wait on ``select``, never in a blocking read); a server that
    exits or stays silent is stopped and reported as a :class:`ViewerError`.

    Parameters
    ----------
    host : str
        The address both listeners bind.
    timeout : float
        Seconds to wait for the URLs.
    command : list of str, optional
        Replaces the server's command line (the tests use it to stand in a server that hangs).

    Returns
    -------
    (subprocess.Popen, str, str)
        The process, its zmq URL and its web URL.

    Raises
    ------
    ViewerError
        When the server exits, or stays silent past ``timeout``.

    Examples
    --------
    >>> process, zmq_url, web_url = start_server()
    >>> web_url.startswith("http://127.0.0.1:")
    True
    >>> stop_server(process)
    """
    code = f"from irb140.meshcat_server import serve; serve({host!r})"
    # the trailing word only names the process, for whoever lists processes (ps, the tests)
    process = subprocess.Popen(list(command or [sys.executable, "-c", code, "meshcat-server"]),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    urls, pending, deadline = {}, b"", time.monotonic() + timeout
    while len(urls) < 2:
        left = deadline - time.monotonic()
        ready = select.select([process.stdout], [], [], left)[0] if left > 0 else []
        chunk = os.read(process.stdout.fileno(), 65536) if ready else b""
        if not chunk:  # end of output (the server exited) or the time is up
            silent = not ready
            stop_server(process, keep_stderr=True)
            error = process.stderr.read().decode(errors="replace")
            process.stderr.close()
            reason = (f"printed no address within {timeout:.0f} s" if silent
                      else f"exited with code {process.returncode}")
            raise ViewerError(f"the meshcat server did not start: it {reason} (is meshcat installed? pip install "
                              f"meshcat){': ' + error[-800:] if error else ''}")
        pending += chunk
        *lines, pending = pending.split(b"\n")
        for line in lines:
            match = re.match(r"^(zmq_url|web_url)=(.*)$", line.decode(errors="replace").strip())
            if match:
                urls[match.group(1)] = match.group(2)
    return process, urls["zmq_url"], urls["web_url"]


def stop_server(process: subprocess.Popen, keep_stderr: bool = False):
    """Stop a server process (SIGTERM, then SIGKILL after 5 s) and wait for it.

    Parameters
    ----------
    process : subprocess.Popen
        From :func:`start_server`.
    keep_stderr : bool
        Leave its stderr open (to read what it said).

    Returns
    -------
    None

    Examples
    --------
    >>> process, _, _ = start_server()
    >>> stop_server(process); process.poll() is not None
    True
    """
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    for stream in (process.stdout, None if keep_stderr else process.stderr):
        with contextlib.suppress(Exception):
            stream.close()


# --- geometry ----------------------------------------------------------------------------------------


__all__ = ["LOOPBACK", "serve", "start_server", "stop_server", "ViewerError"]
