"""``audio-vla train [CONFIG.yaml] [options]``: train the policy from recorded episode bags.

Options override the YAML file's keys (``--set KEY=VALUE`` reaches any key). ``--resume``
continues the run in the output directory from its newest checkpoint, with the config saved
there. Multi-GPU: ``torchrun --nproc_per_node N -m audio_vla_core.cli.main train ...``.
torch is imported inside :func:`run`, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

# flag destination -> config key it sets
FLAG_KEYS = {"data": "data", "preset": "preset", "steps": "steps", "batch_size": "batch_size",
             "lr": "lr", "out": "out", "device": "device", "seed": "seed"}


def add_parser(subparsers: Any) -> None:
    """Add the ``train`` subcommand to the CLI's subparsers."""
    p = subparsers.add_parser(
        "train", help="train the policy from recorded episodes",
        description="Train the Audio-VLA policy on recorded episode bags. Checkpoints go to "
                    "OUT/step-NNNNNN/ and load with Policy.from_checkpoint; OUT/metrics.jsonl "
                    "logs loss, lr, steps/s and validation L1. See configs/train/*.yaml for "
                    "every key.")
    p.add_argument("config", nargs="?", type=Path, help="YAML training config")
    p.add_argument("--data", nargs="+", metavar="GLOB", help="bag folders or globs (** recurses)")
    p.add_argument("--preset", help="model preset (tiny, paper)")
    p.add_argument("--steps", type=int, help="total optimiser steps (the schedule's length)")
    p.add_argument("--batch-size", type=int, help="global batch size")
    p.add_argument("--lr", type=float, help="peak learning rate")
    p.add_argument("--out", help="run directory")
    p.add_argument("--device", help="auto, cpu, cuda or cuda:N")
    p.add_argument("--seed", type=int, help="seed of initialisation, batch order, augmentation")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                   help="set any config key (YAML value), e.g. --set val_every=500")
    p.add_argument("--resume", action="store_true",
                   help="continue the run in --out (or the config's out) from its last checkpoint")
    p.add_argument("--stop-at", type=int, metavar="STEP",
                   help="stop (and save) at this step, keeping the schedule of --steps")
    p.set_defaults(func=run)


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    from audio_vla_core.training.config import parse_assignments

    values = {key: getattr(args, flag) for flag, key in FLAG_KEYS.items()
              if getattr(args, flag) is not None}
    values.update(parse_assignments(args.assignments))
    return values


def _resumed_config(args: argparse.Namespace, overrides: dict[str, Any]):
    """The config saved in the run directory, with only the runtime keys (device, workers)
    changeable: any other difference is an error, so a resumed run never silently changes
    its data or schedule."""
    from audio_vla_core.errors import ConfigError
    from audio_vla_core.training.config import CONFIG_FILE, RUNTIME_KEYS, load_config

    out = overrides.get("out") or (load_config(args.config, overrides).out if args.config
                                   else None)
    if not out:
        raise ConfigError("--resume needs the run directory: --out DIR or a config with out")
    saved_file = Path(out) / CONFIG_FILE
    if not saved_file.is_file():
        raise ConfigError(f"{out} has no {CONFIG_FILE}; nothing to resume")
    saved = load_config(saved_file, {})
    wanted = load_config(args.config or saved_file, overrides)
    stored = saved.to_dict()
    differ = sorted(k for k, v in wanted.to_dict().items()
                    if stored[k] != v and k not in RUNTIME_KEYS)
    if differ:
        raise ConfigError(f"--resume continues {out} with its saved config; "
                          f"these differ from it: {', '.join(differ)}")
    return wanted


def _summary(result, device: str) -> str:
    lines = [f"trained steps {result.first_step} -> {result.step} in {result.seconds:.1f} s "
             f"({result.steps_per_s:.2f} steps/s) on {device}; {result.train_episodes} train / "
             f"{result.val_episodes} val episodes, {result.samples} training steps"]
    if result.damaged_chunks:
        lines.append(f"{result.damaged_chunks} damaged bag chunk(s) left out (see the warnings "
                     f"above; `audio-vla bag check` lists them)")
    if result.loss is not None:
        lines.append(f"last loss {result.loss:.4f}")
    if result.val_l1:
        lines.append("validation L1: " + ", ".join(f"step {s}: {v:.4f}"
                                                    for s, v in result.val_l1))
    if result.checkpoint is not None:
        lines.append(f"checkpoint {result.checkpoint} (Policy.from_checkpoint loads it)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from audio_vla_core.training.config import load_config

    overrides = _overrides(args)
    if args.resume:
        config = _resumed_config(args, overrides)
    else:
        config = load_config(args.config, overrides)
    from audio_vla_core.training.loop import train  # torch: only once the config is sound

    result = train(config, resume=args.resume, stop_at=args.stop_at)
    if os.environ.get("RANK", "0") == "0":
        print(_summary(result, config.device))
    return 0
