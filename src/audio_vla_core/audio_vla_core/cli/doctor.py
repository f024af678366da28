"""`audio-vla doctor`: one table of what works here; exit 1 if the profile lacks something."""

from __future__ import annotations

import argparse
from pathlib import Path

from audio_vla_core.doctor import is_required, run_checks
from audio_vla_core.launch.profile import find_workspace, load_profile


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "doctor",
        help="check what works on this machine",
        description="Check ROS, interfaces, DDS, CAN, audio, cameras, GPU and disk. With "
        "--profile, exit 1 if anything that profile requires is missing.",
    )
    p.add_argument("--profile", help="profile whose requirements decide the exit code")
    p.add_argument("--bags", type=Path, help="bag folder whose free disk to check (default: bags/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    workspace = find_workspace()
    requires: tuple[str, ...] = ()
    if args.profile:
        requires = load_profile(args.profile, workspace).requires
    results = run_checks(args.bags or workspace.parent / "bags")
    title = f"audio-vla doctor ({'profile ' + args.profile if args.profile else 'no profile'})"
    table = Table(title=title, title_justify="left")
    for column in ("check", "status", "needed", "detail"):
        table.add_column(column, overflow="fold" if column == "detail" else "ellipsis")
    failed = []
    for r in results:
        needed = is_required(r, requires)
        if needed and not r.ok:
            failed.append(r.name)
        status = "[green]ok[/]" if r.ok else ("[red]MISSING[/]" if needed else "[yellow]absent[/]")
        table.add_row(r.name, status, "yes" if needed else "no", r.detail)
    console = Console()
    console.print(table)
    if failed:
        console.print(f"[red]missing for this profile: {', '.join(failed)}[/]")
        return 1
    console.print("[green]everything this profile needs is here[/]")
    return 0
