"""``audio-vla report BAGS...``: success rate and mean TCR per method, task and condition.

Reads the final TcrScore and the episode metadata of each bag (layout in
``audio_vla_core.tcr.bags``), prints the table in Markdown and writes it as Markdown, CSV and a
bar chart. Bags that cannot be scored are listed with the reason and left out.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    """Add the ``report`` subcommand to the CLI's subparsers."""
    parser = subparsers.add_parser(
        "report", help="success rate and TCR per method, task and condition from bags",
        description="Summarise scored episodes: success rate and mean TCR per method x task x "
                    "condition (seen/unseen), as Markdown (also printed), CSV and a PNG bar "
                    "chart. Each BAG is a rosbag2 folder, or a folder searched for them.")
    parser.add_argument("bags", nargs="+", type=Path, metavar="BAG")
    parser.add_argument("--out", type=Path, default=Path("tcr_report"), metavar="PREFIX",
                        help="write PREFIX.md, PREFIX.csv and PREFIX.png (default: tcr_report)")
    parser.add_argument("--method", metavar="NAME",
                        help="method of the bags whose metadata names none")
    parser.add_argument("--condition", metavar="seen|unseen",
                        help="condition of the bags whose metadata names none")
    parser.add_argument("--no-chart", action="store_true", help="skip the PNG bar chart")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from audio_vla_core.data.discovery import find_bags
    from audio_vla_core.errors import AudioVlaError
    from audio_vla_core.tcr.bags import CONDITION_KEY, METHOD_KEY, read_episodes
    from audio_vla_core.tcr.report import aggregate, bar_chart, csv_text, markdown

    bags = find_bags(args.bags)
    defaults = {key: value for key, value in ((METHOD_KEY, args.method),
                                              (CONDITION_KEY, args.condition)) if value}
    results, errors = read_episodes(bags, defaults)
    for error in errors:
        print(f"skipped: {error}", file=sys.stderr)
    if not results:
        raise AudioVlaError(f"none of the {len(bags)} bag(s) holds a scored episode")
    disagreements = [r for r in results
                     if r.operator_success is not None and r.operator_success != r.success]
    if disagreements:
        print(f"note: in {len(disagreements)} episode(s) the operator's verdict differs from "
              f"the score's: {', '.join(r.episode_id for r in disagreements)}", file=sys.stderr)
    report = aggregate(results)
    table = markdown(report)
    print(table, end="")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    written = [Path(f"{args.out}.md"), Path(f"{args.out}.csv")]
    written[0].write_text(table)
    written[1].write_text(csv_text(report))
    if not args.no_chart:
        written.append(Path(f"{args.out}.png"))
        bar_chart(report, written[-1])
    print(f"{len(results)} episode(s) from {len(bags)} bag(s)"
          + (f", {len(errors)} skipped" if errors else "")
          + f"; wrote {', '.join(map(str, written))}")
    return 0
