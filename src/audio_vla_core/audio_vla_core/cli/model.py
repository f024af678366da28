"""``audio-vla model``: inspect the policy model (``info``: parameters and FLOPs of a preset).

torch and transformers are imported inside :func:`run`, so the CLI starts fast.
"""
from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import PRESETS, LoraSpec, ModelConfig

if TYPE_CHECKING:
    from audio_vla_core.model.flops import ModelSummary

BF16_BYTES = 2
FP32_BYTES = 4


def add_parser(subparsers: Any) -> None:
    """Add the ``model`` subcommand to the CLI's subparsers."""
    parser = subparsers.add_parser(
        "model", help="inspect the Audio-VLA policy model",
        description="Inspect the Audio-VLA policy model.")
    commands = parser.add_subparsers(dest="model_command", metavar="COMMAND", required=True)
    info = commands.add_parser(
        "info", help="parameters and FLOPs of a preset, counted without allocating weights",
        description="Print total and trainable parameters per component and the FLOPs of one "
                    "forward, counted on the meta device (no weights are allocated).")
    info.add_argument("--preset", default="paper", choices=sorted(PRESETS),
                      help="model preset (default: paper)")
    info.add_argument("--language-tokens", type=int, default=32, metavar="N",
                      help="instruction length in tokens, prompt included (default: 32)")
    info.add_argument("--batch-size", type=int, default=1, metavar="B",
                      help="batch size of the counted forward (default: 1)")
    info.add_argument("--vision-only", action="store_true",
                      help="the ablation without audio tokens")
    info.add_argument("--no-audio-lora", action="store_true",
                      help="the ablation with a frozen audio encoder")
    parser.set_defaults(func=run)


COUNT_UNITS = ("", " k", " M", " B")
FLOP_UNITS = ("", " k", " M", " G", " T")
BYTE_UNITS = (" B", " kB", " MB", " GB")


def _scaled(value: float, units: tuple[str, ...]) -> str:
    """``7_640_882_890`` -> ``7.64 B``: three significant figures, thousands steps."""
    step = 0
    while abs(value) >= 1000 and step < len(units) - 1:
        value /= 1000
        step += 1
    return f"{value:.3g}{units[step]}" if step else f"{value:.0f}{units[0]}"


def _describe(spec: LoraSpec | None) -> str:
    return f"r={spec.r}" if spec else "frozen"


def _report(config: ModelConfig, summary: ModelSummary) -> None:
    print(f"Audio-VLA model, preset {config.name!r} "
          f"(counted on the meta device; no weights allocated)")
    rows = [(c.name, c.params, c.trainable, c.flops) for c in summary.components]
    rows.append(("total", summary.params, summary.trainable, summary.flops))
    print(f"{'component':<20}{'parameters':>12}{'trainable':>12}{'FLOP/forward':>14}")
    for name, params, trainable, flops in rows:
        print(f"{name:<20}{_scaled(params, COUNT_UNITS):>12}{_scaled(trainable, COUNT_UNITS):>12}"
              f"{_scaled(flops, FLOP_UNITS):>14}")
    vision = config.vision
    parts = [f"{summary.language_tokens} language",
             f"{len(vision.cameras) * vision.tokens_per_image} vision "
             f"({len(vision.cameras)} x {vision.tokens_per_image})",
             f"{config.audio_tokens} audio", "1 proprio", f"{config.action_tokens} action"]
    print(f"sequence: {' + '.join(parts)} = {summary.sequence_length} tokens; "
          f"batch {summary.batch_size}")
    print(f"FLOPs per forward: {_scaled(summary.flops, FLOP_UNITS)}FLOP "
          f"(K={config.chunk_size} x D={config.action_dim} actions in one pass)")
    audio = next((c.params for c in summary.components if c.name == "audio"), 0)
    weights = (summary.params - audio) * BF16_BYTES + audio * FP32_BYTES
    print(f"inference weights: {_scaled(weights, BYTE_UNITS)} (bf16, audio head in fp32)")
    audio_lora = "none (vision_only)" if config.vision_only else _describe(
        config.audio.lora if config.audio_lora else None)
    print(f"lora: vision {_describe(vision.lora)}, llm {_describe(config.llm.lora)}, "
          f"audio {audio_lora}")


def run(args: argparse.Namespace) -> int:
    """Print the summary; a bad option is a ConfigError (the CLI's one-line error, exit 2)."""
    if args.language_tokens < 1 or args.batch_size < 1:
        raise ConfigError("--language-tokens and --batch-size must be >= 1")
    from audio_vla_core.model.config import preset
    from audio_vla_core.model.flops import summarize

    config = preset(args.preset, vision_only=args.vision_only, audio_lora=not args.no_audio_lora)
    _report(config, summarize(config, language_tokens=args.language_tokens,
                              batch_size=args.batch_size))
    return 0
