"""`audio-vla bag info|check|recover BAG`: inspect and repair recorded episodes."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bag",
        help="inspect, check and recover recorded bags",
        description="Inspect, check and recover rosbag2 MCAP episode bags.",
    )
    verbs = p.add_subparsers(dest="verb", metavar="VERB", required=True)
    info = verbs.add_parser("info", help="topics, counts, rates, duration, episode metadata")
    check = verbs.add_parser(
        "check", help="read every message: damaged chunks, gaps, drops, coverage (exit 1 if any)"
    )
    recover = verbs.add_parser(
        "recover", help="make a bag readable: re-index it, keep every intact chunk (exit 1 if "
        "damaged chunks were lost)")
    for verb, func in ((info, run_info), (check, run_check), (recover, run_recover)):
        verb.add_argument("bag", type=Path, help="bag folder (metadata.yaml and its .mcap files)")
        verb.set_defaults(func=func)


def run_info(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from audio_vla_core.recording.inspect import read_metadata

    meta = read_metadata(args.bag)
    duration = meta["duration"]["nanoseconds"] / 1e9
    table = Table(
        title=f"{args.bag}  ({duration:.2f} s, {meta['message_count']} messages)",
        title_justify="left",
    )
    for column in ("topic", "type", "count", "mean rate (Hz)"):
        table.add_column(column, justify="left" if column in ("topic", "type") else "right")
    for entry in meta["topics_with_message_count"]:
        topic, count = entry["topic_metadata"], entry["message_count"]
        rate = count / duration if duration > 0 else 0.0
        table.add_row(topic["name"], topic["type"], str(count), f"{rate:.2f}")
    console = Console()
    console.print(table)
    size = sum(p.stat().st_size for p in args.bag.glob("*.mcap"))
    console.print(f"size {size / 1e6:.1f} MB, storage {meta['storage_identifier']}")
    for key, value in (meta.get("custom_data") or {}).items():
        console.print(f"  {key}: {value}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from audio_vla_core.recording.inspect import check

    result = check(args.bag)
    table = Table(title=f"{args.bag}  ({result.duration_s:.2f} s)", title_justify="left")
    for column in ("topic", "count", "rate (Hz)", "longest gap (ms)", "problems"):
        table.add_column(column)
    for t in result.topics.values():
        table.add_row(
            t.name,
            str(t.count),
            f"{t.rate_hz:.2f}",
            f"{t.max_gap_s * 1e3:.1f}",
            "; ".join(t.problems) or "-",
        )
    console = Console()
    console.print(table)
    if result.coverage is not None:
        console.print(f"leader/follower coverage of 25 Hz steps: {result.coverage:.1%}")
    if result.problems:
        console.print("[red]problems:[/]\n" + "\n".join(f"  {p}" for p in result.problems))
        return 1
    console.print("[green]no gaps or drops[/]")
    return 0


def run_recover(args: argparse.Namespace) -> int:
    """Exit 0 when nothing was lost, 1 when damaged chunks had to be left out."""
    from audio_vla_core.recording.recover import recover

    result = recover(args.bag)
    if result.complete:
        print(f"{result.folder}: was complete; metadata.yaml rewritten, "
              f"{result.messages} messages")
        return 0
    print(f"{result.folder}: recovered {result.messages} messages; rewrote "
          f"{', '.join(result.rewritten)} from their intact chunks (originals kept as "
          f"*.mcap.orig)")
    if result.lost:
        print("found:\n" + "\n".join(f"  {line}" for line in result.lost))
    return 1 if result.lost_chunks else 0
