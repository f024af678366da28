"""A slow disk for tests, injected at interpreter start-up (Python imports ``sitecustomize``
from PYTHONPATH): files opened for writing through ``pathlib`` under ``$SLOW_DISK_DIR`` accept
at most ``$SLOW_DISK_MBPS`` MB/s, each write blocking as on a saturated USB stick or network
share. The process under test runs its own code unchanged."""

import os
import pathlib
import time

_DIR = os.environ.get("SLOW_DISK_DIR", "")
_RATE = float(os.environ.get("SLOW_DISK_MBPS", "0") or 0) * 1e6


class _SlowFile:
    def __init__(self, file) -> None:
        self._file = file
        self._due = time.monotonic()

    def write(self, data) -> int:
        written = self._file.write(data)
        self._due = max(self._due, time.monotonic()) + len(data) / _RATE
        delay = self._due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        return written

    def __getattr__(self, name):
        return getattr(self._file, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self._file.close()


if _DIR and _RATE > 0:
    _open = pathlib.Path.open

    def _slow_open(self, mode="r", *args, **kwargs):
        file = _open(self, mode, *args, **kwargs)
        if any(m in mode for m in "wax") and str(self.resolve()).startswith(_DIR):
            return _SlowFile(file)
        return file

    pathlib.Path.open = _slow_open
