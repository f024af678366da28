"""`audio-vla record`: the data collector's tool. Starts (or attaches to) a teleop graph with
its recorder, then runs episodes from the keyboard, or unattended with `--duration`."""

from __future__ import annotations

import argparse
import os
import select
import shutil
import signal
import sys
import termios
import threading
import time
import tty
from datetime import datetime
from pathlib import Path

from audio_vla_core.cli.up import add_overrides
from audio_vla_core.errors import ConfigError

RECORDER = "/recorder"
SERVICE_WAIT_S = 60.0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record",
        help="record teleoperated demonstrations, one bag per episode",
        description="Record demonstrations: keys s start, y stop as success, n stop as failure, "
        "r re-record (discard and restart), q quit. With --duration, episodes run unattended.",
    )
    p.add_argument("--task", required=True, help="task name (a folder under OUT), e.g. S5GO")
    p.add_argument("--instruction", required=True, help="the instruction the policy will get")
    p.add_argument(
        "--profile",
        default="sim-teleop",
        help="launch profile with a recorder node (teleop: real arms; sim-teleop: "
        "piper-sim's scripted leader); default sim-teleop",
    )
    p.add_argument("--attach", action="store_true", help="use a graph that is already running")
    p.add_argument("--episodes", type=int, default=1, metavar="N")
    p.add_argument("--duration", type=float, metavar="S", help="unattended: S seconds per episode")
    p.add_argument("--out", type=Path, help="bag root (default bags/); an attached recorder "
                   "writes to its own output_dir")
    p.add_argument("--operator", default=os.environ.get("USER", ""))
    add_overrides(p)
    p.set_defaults(func=run)


class _RosRecorder:
    """Service clients of the recorder node and its diagnostics, from a background spin."""

    def __init__(self, task: str, instruction: str, operator: str) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node

        from audio_vla_core.dds import apply_default_profile
        from audio_vla_core.ros import qos
        from audio_vla_msgs.srv import StartEpisode, StopEpisode

        apply_default_profile()
        self._rclpy = rclpy
        self._request = StartEpisode.Request(
            task=task, instruction=instruction, operator_name=operator
        )
        self._stop_type = StopEpisode
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self.node = Node("record_cli", context=self._context)
        self._start_client = self.node.create_client(StartEpisode, f"{RECORDER}/start_episode")
        self._stop_client = self.node.create_client(StopEpisode, f"{RECORDER}/stop_episode")
        self.counts: dict[str, tuple[float, int]] = {}
        self.rates: dict[str, float] = {}
        self.state = "waiting for the recorder"
        self.node.create_subscription(
            DiagnosticArray, "/diagnostics", self._on_diagnostics, qos.DIAGNOSTICS
        )
        self._executor = rclpy.executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._closing.is_set():
            self._executor.spin_once(timeout_sec=0.1)

    def _on_diagnostics(self, array) -> None:
        now = time.monotonic()
        for status in array.status:
            if not status.name.endswith(": recorder"):
                continue
            self.state = status.message
            for kv in status.values:
                if kv.key.startswith("count "):
                    topic, count = kv.key[6:], int(kv.value)
                    last = self.counts.get(topic)
                    if last is not None and now > last[0]:
                        self.rates[topic] = (count - last[1]) / (now - last[0])
                    self.counts[topic] = (now, count)

    def wait_ready(self) -> None:
        if not self._start_client.wait_for_service(timeout_sec=SERVICE_WAIT_S):
            raise ConfigError(
                f"no recorder answers at {RECORDER}/start_episode after "
                f"{SERVICE_WAIT_S:g} s; is a profile with a recorder node running?"
            )

    def _call(self, client, request):
        future = client.call_async(request)
        deadline = time.monotonic() + 120
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        if not future.done():
            raise ConfigError(f"{client.srv_name} did not answer within 120 s")
        return future.result()

    def start(self) -> tuple[bool, str, str]:
        r = self._call(self._start_client, self._request)
        return r.accepted, r.episode_id, r.message

    def stop(self, success: bool, notes: str) -> tuple[bool, str]:
        r = self._call(self._stop_client, self._stop_type.Request(success=success, notes=notes))
        return r.accepted, r.message

    def close(self) -> None:
        self._closing.set()
        self._thread.join(timeout=2)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self._context)


def _start_graph(args: argparse.Namespace, log_path: Path):
    from audio_vla_core.launch.profile import find_workspace, load_profile
    from audio_vla_core.launch.supervisor import Supervisor

    profile = load_profile(
        args.profile, find_workspace(), [*args.set, f"recorder.output_dir={args.out.resolve()}"]
    )
    log = log_path.open("w")
    supervisor = Supervisor(profile, out=log)
    result: list[int] = []
    thread = threading.Thread(
        target=lambda: result.append(supervisor.run(handle_signals=False)), daemon=True
    )
    thread.start()
    return supervisor, thread, result, log


def _table(session, client, started: float | None):
    from rich.markup import escape
    from rich.table import Table

    from audio_vla_core.recording.session import expected_rate, low_rates

    elapsed = f"{time.monotonic() - started:.1f} s" if started else "-"
    free_gb = shutil.disk_usage(session.root).free / 1e9
    current = session.current[0] if session.current else "idle"
    table = Table(
        title=f"{current}  {elapsed}   done {len(session.done)}/{session.episodes}   "
        f"{free_gb:.1f} GB free",
        title_justify="left",
        caption="  ".join(escape(f"[{k}] {label}") for k, (label, _) in session.keys.items()),
    )
    for column in ("topic", "messages", "rate (Hz)", "expected"):
        table.add_column(column)
    for topic, (_, count) in sorted(client.counts.items()):
        table.add_row(
            topic, str(count), f"{client.rates.get(topic, 0.0):.1f}", f"{expected_rate(topic):g}"
        )
    for warning in low_rates(client.rates):
        table.add_row(f"[yellow]low: {warning}[/]", "", "", "")
    return table


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from audio_vla_core.recording.episodes import check_task
    from audio_vla_core.recording.session import Session

    check_task(args.task)
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    interactive = args.duration is None
    if interactive and not sys.stdin.isatty():
        raise ConfigError("no terminal to read keys from: give --duration S for an unattended run")
    if args.attach and args.out is not None:
        raise ConfigError(
            "--out applies to a graph that record starts; an attached recorder writes to its "
            "own output_dir (start it with `audio-vla up PROFILE --set recorder.output_dir=DIR`)"
        )
    if args.attach and args.set:
        raise ConfigError("--set applies to a graph that record starts; give it to "
                          "`audio-vla up PROFILE --set ...` for the graph you attach to")
    console = Console(highlight=False)
    graph = None
    if not args.attach:
        args.out = (args.out or Path("bags")).resolve()
        args.out.mkdir(parents=True, exist_ok=True)
        log_path = args.out / f"record-{datetime.now():%Y%m%d-%H%M%S}.log"
        graph = _start_graph(args, log_path)
        console.print(f"started profile '{args.profile}'; node logs in {log_path}")
    # SIGTERM (a service manager, a closing terminal) stops like Ctrl-C: the episode in progress
    # is closed and the graph this command started is shut down, not orphaned.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    client = _RosRecorder(args.task, args.instruction, args.operator)
    session = Session(client, args.out, args.episodes, console.print)
    try:
        client.wait_ready()
        if interactive:
            _interactive(session, client, console)
        else:
            _unattended(session, client, args.duration, console)
    except KeyboardInterrupt:
        session.stop_quit()
    finally:
        client.close()
        if graph is not None:
            supervisor, thread, result, log = graph
            supervisor.request_stop("recording finished")
            thread.join(timeout=10)
            log.close()
    ok = sum(1 for _, success in session.done if success)
    where = args.out or "the attached recorder's output_dir"
    console.print(f"{len(session.done)} episode(s) recorded, {ok} successful, in {where}")
    for episode_id, success in session.done:
        console.print(f"  {episode_id}: {'success' if success else 'failure'}")
    return 0


def _unattended(session, client, duration: float, console) -> None:
    from audio_vla_core.recording.session import low_rates

    while not session.finished:
        session.start()
        if session.current is None:
            raise ConfigError("the recorder refused to start an episode (see above)")
        t0 = time.monotonic()
        while time.monotonic() - t0 < duration:
            time.sleep(min(1.0, duration - (time.monotonic() - t0)))
            for warning in low_rates(client.rates):
                console.print(f"[yellow]warning: {warning}[/]")
        session.stop(True, f"unattended, {duration:g} s")


def _interactive(session, client, console) -> None:
    from rich.live import Live

    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    tty.setcbreak(fd)
    started = None
    try:
        with Live(_table(session, client, started), console=console, refresh_per_second=4) as live:
            while not session.finished:
                ready, _, _ = select.select([sys.stdin], [], [], 0.25)
                if ready:
                    key = sys.stdin.read(1).lower()
                    action = session.keys.get(key)
                    if action:
                        action[1]()
                        started = time.monotonic() if session.current else None
                live.update(_table(session, client, started))
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
