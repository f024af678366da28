"""Runs one in-process target's cases in a worker process under a watchdog.

The worker publishes the index and start time of the case it is running in shared memory and
sends one message per crash or wrongly accepted input. A case running past the limit (or a
worker that dies) is recorded, the worker is killed, and a fresh one resumes at the next case;
it first regenerates the case that hung or killed its predecessor, so the report can show it.
"""
from __future__ import annotations

import multiprocessing as mp
import resource
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from report import Result

SETUP_LIMIT_S = 300.0
MEMORY_LIMIT = 4 << 30  # address space per process: a runaway input fails, not the machine


def limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _worker(name: str, root: str, tmp: str, paths: list[str], seed: int, start: int, stop: int,
            describe: list[int], progress: Any, conn: Any) -> None:
    limit_memory()
    sys.path[:0] = paths
    import decoders
    from mutate import case_rng

    import audio_vla_core

    target = decoders.TARGETS[name](Path(root), Path(tmp))
    target.setup()
    conn.send(("code", audio_vla_core.__file__))
    for index in describe:
        conn.send(("shown", index, target.show(target.generate(case_rng(seed, name, index)))))
    seen: set[str] = set()
    for index in range(start, stop):
        case = target.generate(case_rng(seed, name, index))
        progress[1] = time.monotonic()
        progress[0] = index
        kind, cls = None, ""
        try:
            result = target.call(case)
        except target.expected:
            pass
        except (Exception, SystemExit) as e:
            kind, cls = "crash", type(e).__name__
            detail = str(e)
        else:
            verdict = target.oracle(case, result)
            if verdict:
                kind, (cls, _, detail) = "wrong", verdict.partition(" ")
        if kind:
            shown = None
            if cls not in seen:
                seen.add(cls)
                shown = f"{target.show(case)} -> {decoders.shorten(detail, 120)}"
            conn.send((kind, index, cls, shown))
    progress[0] = -1
    conn.send(("done", stop))


def run_target(name: str, root: Path, paths: list[str], seed: int, cases: int,
               limit_s: float) -> Result:
    """All ``cases`` of ``name``, resuming after each hang or dead worker."""
    with tempfile.TemporaryDirectory(prefix=f"fuzz-{name}-") as tmp:
        return _run(name, root, tmp, paths, seed, cases, limit_s)


def _run(name: str, root: Path, tmp: str, paths: list[str], seed: int, cases: int,
         limit_s: float) -> Result:
    ctx = mp.get_context("spawn")
    result = Result(name)
    t0 = time.monotonic()
    start, describe, labels = 0, [], {}
    while start < cases or describe:
        progress = ctx.Array("d", [-1.0, time.monotonic()], lock=False)
        receiver, sender = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_worker, daemon=True, args=(
            name, str(root), tmp, paths, seed, start, cases, describe, progress, sender))
        proc.start()
        sender.close()
        describe, started, done, hung_at = [], time.monotonic(), False, None
        while not done:
            if receiver.poll(0.2):
                try:
                    message = receiver.recv()
                except EOFError:
                    break
                done = _handle(result, message, labels)
                continue
            index, since = int(progress[0]), progress[1]
            if index >= 0 and time.monotonic() - since > limit_s:
                hung_at = index
                break
            if index < 0 and time.monotonic() - started > SETUP_LIMIT_S:
                raise RuntimeError(f"{name}: worker setup took over {SETUP_LIMIT_S:.0f} s")
            if not proc.is_alive() and not receiver.poll():
                break
        if hung_at is None:
            proc.join(5.0)  # a worker that failed is still writing its traceback
        proc.kill()
        proc.join()
        if done:
            break
        index = hung_at if hung_at is not None else int(progress[0])
        if index < 0:
            raise RuntimeError(f"{name}: worker died during setup (exit {proc.exitcode})")
        if hung_at is not None:
            result.hangs += 1
            labels[index] = "hang"
        else:
            labels[index] = f"WorkerDied({proc.exitcode})"
            result.crashes[labels[index]] += 1
        describe, start = [index], index + 1
    result.cases = cases
    result.wall_s = time.monotonic() - t0
    return result


def _handle(result: Result, message: tuple, labels: dict[int, str]) -> bool:
    kind = message[0]
    if kind == "code":
        result.code = message[1]
    elif kind == "shown":
        result.example(labels[message[1]], message[2])
    elif kind in ("crash", "wrong"):
        _, _index, cls, shown = message
        (result.crashes if kind == "crash" else result.silent)[cls] += 1
        if shown:
            result.example(cls, shown)
    return kind == "done"
