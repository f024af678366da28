"""The training config: one frozen dataclass, read from YAML strictly, plus the model it builds.

Unknown keys are errors naming the file and the closest known key, so a typo never silently
trains with a default; every value's type and range is checked (an integer is a fine float,
bool is no integer, NaN and infinities are refused). Values given on the command line
(``--set key=value``) are parsed as YAML scalars and checked the same way.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import PRESETS
from audio_vla_core.model.fields import (
    COUNT,
    FRACTION,
    NON_NEGATIVE,
    POSITIVE,
    SIZE,
    Checked,
    bounded,
    from_data,
)

if TYPE_CHECKING:
    from audio_vla_core.model.config import ModelConfig

# ablation name -> ModelConfig fields it sets (the paper's two ablations)
ABLATIONS: dict[str, dict[str, bool]] = {
    "none": {},
    "vision_only": {"vision_only": True},
    "no_audio_lora": {"audio_lora": False},
}
PRETRAINED_KEYS = ("llm", "audio", "dinov2", "siglip")
CONFIG_FILE = "train_config.yaml"  # a run directory's copy of its config
# keys a resumed run may change: where it runs and lives, not what it trains
RUNTIME_KEYS = frozenset({"out", "device", "num_workers", "index_cache"})


DEVICE = re.compile(r"auto|cpu|cuda(:\d+)?")


@dataclass(frozen=True)
class TrainConfig(Checked):
    """Everything a run depends on; saved as ``train_config.yaml`` in the run directory.

    ``batch_size`` is the global batch, split evenly over DDP processes. ``pretrained`` maps
    ``llm``, ``audio`` or a tower family to a local weights path; ``tokenizer`` defaults to the
    LLM's and, for a preset with neither (``tiny``), a word-level one is built from the
    instructions. ``lr`` follows a linear warmup then a cosine decay to ``min_lr`` at ``steps``.
    ``val_samples`` caps validation to that many steps, evenly spread over the held-out ones.
    ``index_cache`` keeps each bag's scan (None: scan every time).
    """

    data: tuple[str, ...] = ()
    out: str = "runs/train"
    preset: str = "tiny"
    steps: int = bounded(SIZE, 50_000)
    batch_size: int = bounded(SIZE, 8)
    lr: float = bounded(POSITIVE, 1e-4)
    min_lr: float = bounded(NON_NEGATIVE, 0.0)
    warmup_steps: int = bounded(COUNT, 0)
    weight_decay: float = bounded(NON_NEGATIVE, 0.0)
    grad_clip: float = bounded(NON_NEGATIVE, 1.0)
    lora_rank: int | None = bounded(SIZE, None)
    train_backbone: bool = False
    ablation: str = "none"
    seed: int = bounded(COUNT, 0)
    val_fraction: float = bounded(FRACTION, 0.1)
    val_every: int = bounded(COUNT, 1000)
    val_samples: int | None = bounded(SIZE, None)
    save_every: int = bounded(COUNT, 5000)
    log_every: int = bounded(SIZE, 10)
    augment: bool = True
    num_workers: int = bounded(COUNT, 2)
    device: str = "auto"
    tokenizer: str | None = None
    pretrained: dict[str, str] = field(default_factory=dict)
    index_cache: str | None = "~/.cache/audio-vla/index"

    def check(self) -> None:
        if not self.data:
            raise ConfigError("training needs data: one or more bag globs")
        texts = {"out": self.out, "tokenizer": self.tokenizer, "index_cache": self.index_cache,
                 **{f"data[{i}]": d for i, d in enumerate(self.data)},
                 **{f"pretrained.{k}": v for k, v in self.pretrained.items()}}
        empty = [key for key, text in texts.items() if text is not None and not text.strip()]
        if empty:
            raise ConfigError(f"{empty[0]} must not be empty")
        if self.min_lr > self.lr:
            raise ConfigError(f"min_lr {self.min_lr} exceeds lr {self.lr}")
        if not DEVICE.fullmatch(self.device):
            raise ConfigError(f"device must be auto, cpu, cuda or cuda:N, got {self.device!r}")
        if self.preset not in PRESETS:
            raise ConfigError(f"unknown model preset {self.preset!r}; known: {', '.join(PRESETS)}")
        if self.ablation not in ABLATIONS:
            raise ConfigError(f"unknown ablation {self.ablation!r}; known: {', '.join(ABLATIONS)}")
        unknown = sorted(set(self.pretrained) - set(PRETRAINED_KEYS))
        if unknown:
            raise ConfigError(f"pretrained: unknown component(s) {', '.join(unknown)}; "
                              f"known: {', '.join(PRETRAINED_KEYS)}")

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["data"] = list(self.data)
        return data

    def model_config(self) -> ModelConfig:
        """The preset with this run's ablation, LoRA rank and pretrained paths applied."""
        from audio_vla_core.model.config import preset

        config = preset(self.preset, **ABLATIONS[self.ablation])
        if self.lora_rank is not None:
            config = _with_lora_rank(config, self.lora_rank)
        if self.train_backbone:
            config = _replace(config, llm=_replace(config.llm, train_base=True))
        return _with_pretrained(config, self.pretrained)


def _replace(obj: Any, **changes: Any) -> Any:
    try:
        return dataclasses.replace(obj, **changes)
    except TypeError as e:
        raise ConfigError(str(e)) from e


def _with_lora_rank(config: ModelConfig, rank: int) -> ModelConfig:
    """Every LoRA-adapted component at ``rank`` (alpha kept), as the paper's single rank."""
    def ranked(spec):
        return None if spec is None else _replace(spec, r=rank)

    return _replace(
        config,
        vision=_replace(config.vision, lora=ranked(config.vision.lora)),
        llm=_replace(config.llm, lora=ranked(config.llm.lora)),
        audio=_replace(config.audio, lora=ranked(config.audio.lora)),
    )


def _with_pretrained(config: ModelConfig, paths: Mapping[str, str]) -> ModelConfig:
    families = {t.family for t in config.vision.towers}
    missing = sorted(set(paths) - families - {"llm", "audio"})
    if missing:
        raise ConfigError(f"pretrained: preset {config.name} has no {', '.join(missing)}")
    towers = tuple(_replace(t, pretrained=paths[t.family]) if t.family in paths else t
                   for t in config.vision.towers)
    return _replace(
        config,
        vision=_replace(config.vision, towers=towers),
        llm=_replace(config.llm, pretrained=paths.get("llm", config.llm.pretrained)),
        audio=_replace(config.audio, pretrained=paths.get("audio", config.audio.pretrained)),
    )


def config_from_dict(data: Mapping[str, Any], where: str) -> TrainConfig:
    """A :class:`TrainConfig` from a mapping; unknown keys name the closest known one, and
    every error starts with ``where`` (the file, or "command line")."""
    if isinstance(data.get("data"), str):
        data = {**data, "data": [data["data"]]}  # one glob needs no list
    return from_data(TrainConfig, data, where, complete=False)


def _yaml(text: str, where: str) -> Any:
    try:
        return yaml.safe_load(text)
    except RecursionError as e:
        raise ConfigError(f"{where}: nests too deeply") from e
    except (yaml.YAMLError, ValueError) as e:  # ValueError: an integer past Python's digit limit
        raise ConfigError(f"{where}: not valid YAML: {' '.join(str(e).split())}") from e


def parse_assignments(assignments: list[str]) -> dict[str, Any]:
    """``["steps=30", "data=[a, b]"]`` -> ``{"steps": 30, "data": ["a", "b"]}`` (YAML values)."""
    values = {}
    for item in assignments:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        values[key.strip()] = _yaml(text, f"--set {item!r}")
    return values


def load_config(path: Path | None, overrides: Mapping[str, Any]) -> TrainConfig:
    """The YAML file at ``path`` (if any) with ``overrides`` on top."""
    data: dict[str, Any] = {}
    where = "command line"
    if path is not None:
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as e:
            raise ConfigError(f"cannot read train config {path}: {e.strerror}") from e
        except UnicodeDecodeError as e:
            raise ConfigError(f"{path} is not UTF-8 text (byte {e.start})") from e
        loaded = _yaml(text, str(path))
        if loaded is not None and not isinstance(loaded, dict):
            raise ConfigError(f"{path}: a train config is a mapping of keys to values")
        data = dict(loaded or {})
        where = str(path)
    data.update(overrides)
    return config_from_dict(data, where)


def save_config(config: TrainConfig, path: Path) -> None:
    path.write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))
