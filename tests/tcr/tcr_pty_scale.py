"""A scale in continuous-output mode behind a pseudo-terminal, reached through a stable symlink.

The reader under test opens ``path`` (a symlink to the pty's slave, as udev gives a USB scale a
stable name). ``unplug()`` closes the master, so an open reader gets EIO, and removes the link;
``plug()`` makes a fresh pty and points the link at it, as re-plugging a USB adapter does.
"""

from __future__ import annotations

import errno
import os
import threading
import tty
from collections.abc import Callable
from pathlib import Path


class PtyScale:
    def __init__(
        self, path: Path, line: Callable[[int], str | None], rate_hz: float = 25.0
    ) -> None:
        """``line(n)`` gives the n-th line to send (without its line end); None sends nothing,
        as a scale that has gone quiet."""
        self.path = path
        self.line = line
        self.period = 1.0 / rate_hz
        self.sent = 0
        self.terminator = b"\r\n"
        self._master: int | None = None
        self._slave: int | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._write, daemon=True)
        self.plug()
        self._thread.start()

    def plug(self) -> None:
        with self._lock:
            master, slave = os.openpty()
            tty.setraw(slave)  # no echo or CR/LF translation before the reader sets its mode
            os.set_blocking(master, False)
            self._master, self._slave = master, slave
            self.path.unlink(missing_ok=True)
            self.path.symlink_to(os.ttyname(slave))

    def unplug(self) -> None:
        with self._lock:
            for fd in (self._master, self._slave):
                if fd is not None:
                    os.close(fd)
            self._master = self._slave = None
            self.path.unlink(missing_ok=True)

    def send(self, text: str) -> None:
        """Write raw text now (no line end added); dropped while unplugged or when full."""
        with self._lock:
            if self._master is None:
                return
            try:
                os.write(self._master, text.encode("ascii", "replace"))
            except BlockingIOError:
                pass
            except OSError as e:
                if e.errno != errno.EIO:
                    raise

    def _write(self) -> None:
        while not self._stop.wait(self.period):
            if self._master is None:
                continue
            text = self.line(self.sent)
            self.sent += 1
            if text is not None:
                self.send(text + self.terminator.decode())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.unplug()
