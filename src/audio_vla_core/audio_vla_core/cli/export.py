"""``audio-vla export lerobot BAGS... OUT``: recorded episodes as a LeRobot v3.0 dataset.

pyarrow, pandas and OpenCV are imported inside :func:`run`, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    """Add the ``export`` subcommand (verb ``lerobot``) to the CLI's subparsers."""
    p = subparsers.add_parser(
        "export", help="export recorded episodes to other dataset formats",
        description="Export recorded episode bags to other dataset formats.")
    formats = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    lerobot = formats.add_parser(
        "lerobot", help="LeRobot dataset v3.0 (parquet + mp4, meta/info.json, stats.json)",
        description="Write the episodes' 25 Hz steps as a LeRobot v3.0 dataset: camera mp4s, "
                    "observation.state (follower joints), action (leader joints), "
                    "observation.audio (the step's contact-mic window) and the instruction as "
                    "the task.")
    lerobot.add_argument("bags", nargs="+", metavar="BAGS",
                         help="bag folders or globs (** recurses; a folder of bags is searched)")
    lerobot.add_argument("out", type=Path, metavar="OUT", help="new dataset folder")
    lerobot.add_argument("--robot-type", default="agilex_piper",
                         help="info.json robot_type (default: agilex_piper)")
    lerobot.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from audio_vla_core.data.discovery import find_bags
    from audio_vla_core.data.index import build_index
    from audio_vla_core.data.spec import DatasetSpec
    from audio_vla_core.export.lerobot import LeRobotExport

    spec = DatasetSpec(image_size=None)
    episodes = [build_index(bag, spec) for bag in tqdm(find_bags(args.bags), desc="indexing",
                                                        unit="bag", leave=False)]
    export = LeRobotExport(episodes, args.out, spec, robot_type=args.robot_type)
    with tqdm(total=sum(e.steps for e in episodes), desc="exporting", unit="frame") as bar:
        summary = export.run(bar.update)
    print(f"{summary.out}: {summary.episodes} episodes, {summary.frames} frames at {spec.fps} fps, "
          f"{summary.tasks} task(s); {summary.data_files} parquet and {summary.video_files} mp4 "
          f"file(s)")
    return 0
