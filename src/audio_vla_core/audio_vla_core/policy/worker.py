"""Inference off the executor thread: the newest observation waits, older ones are replaced,
so a slow forward delays the next chunk but never queues stale work."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any


class InferenceWorker:
    def __init__(
        self,
        predict: Callable[[Any], Any],
        on_result: Callable[[Any, Any, float], None],
        on_error: Callable[[Exception], None],
    ) -> None:
        self._predict = predict
        self._on_result = on_result
        self._on_error = on_error
        self._pending: Any = None
        self._cond = threading.Condition()
        self._closed = False
        self.busy = False
        self.replaced = 0
        self._thread = threading.Thread(target=self._run, name="inference", daemon=True)
        self._thread.start()

    def submit(self, job: Any) -> None:
        with self._cond:
            if self._pending is not None:
                self.replaced += 1
            self._pending = job
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                job, self._pending = self._pending, None
                self.busy = True
            t0 = time.perf_counter()
            try:
                result = self._predict(job)
            except Exception as e:  # reported, the worker lives on for the next observation
                self._on_error(e)
            else:
                self._on_result(job, result, time.perf_counter() - t0)
            finally:
                self.busy = False

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify()
        self._thread.join(timeout=10)
