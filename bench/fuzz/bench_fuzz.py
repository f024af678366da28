"""Fuzz campaign: seeded mutated and random inputs through every decoder and parser in-process,
and corrupted bags, checkpoints, profiles and images through the command lines.

Counts, per target, crashes (an exception other than the documented error, by class), inputs
accepted that should not have been, and hangs (a case over --limit seconds); for command lines
also tracebacks, exit codes outside 0/2 (and 1 where documented) and damage passed as sound.
Defaults: 100,000 cases per pure decoder, 3,000 per file-based one (profiles, metadata.yaml,
config.json: they parse YAML or JSON in pure Python), a few dozen per command line: about
15 minutes on two busy cores. ``--quick`` runs 2,000 / 100 / a handful per command line.

Run: .venv/bin/python bench/fuzz/bench_fuzz.py [--seed 0] [--src CHECKOUT] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import commands
import report
from decoders import FILE_TARGETS, TARGETS
from runner import run_target

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("audio_vla_core", "piper_driver", "contact_mic", "audio_vla_sim")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cases", type=int, default=100_000, help="cases per pure decoder")
    p.add_argument("--file-cases", type=int, default=3_000, help="cases per file-based decoder")
    p.add_argument("--quick", action="store_true", help="a short run to see that it works")
    p.add_argument("--limit", type=float, default=2.0, help="seconds before a case is a hang")
    p.add_argument("--src", type=Path, default=REPO,
                   help="checkout whose src/ packages and files are tested (default: this one)")
    p.add_argument("--only", nargs="+", metavar="TARGET",
                   help=f"some targets: {', '.join([*TARGETS, *commands.SUITES])}")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = p.parse_args()
    if args.quick:
        args.cases, args.file_cases = 2_000, 100
    root = args.src.resolve()
    paths = [str(root / "src" / pkg) for pkg in PACKAGES]
    wanted = set(args.only or [*TARGETS, *commands.SUITES])
    results = []
    for name in TARGETS:
        if name not in wanted:
            continue
        cases = args.file_cases if name in FILE_TARGETS else args.cases
        result = run_target(name, root, paths, args.seed, cases, args.limit)
        if not result.code.startswith(str(root)):
            sys.exit(f"{name}: imported {result.code}, not the checkout under {root}")
        print(f"{name}: {result.cases} cases in {result.wall_s:.0f} s", flush=True)
        results.append(result)
    for name in commands.SUITES:
        if name not in wanted:
            continue
        t0 = time.monotonic()
        rows = commands.run_suite(name, root, paths, args.seed, args.quick)
        print(f"{name}: {rows[0].cases} cases in {time.monotonic() - t0:.0f} s", flush=True)
        results += rows
    print(f"\ncode under test: {root} (seed {args.seed})")
    report.print_table(results)
    if args.json:
        args.json.write_text(json.dumps([vars(r) for r in results], indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
