"""The training config: one frozen dataclass, read from YAML strictly, plus the model it builds.

Unknown keys are errors naming the file and the closest known key, so a typo never silently
trains with a default. Values given on the command line (``--set key=value``) are parsed as
YAML scalars and checked the same way.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, get_args, get_origin, get_type_hints

import yaml

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import PRESETS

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


@dataclass(frozen=True)
class TrainConfig:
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
    steps: int = 50_000
    batch_size: int = 8
    lr: float = 1e-4
    min_lr: float = 0.0
    warmup_steps: int = 0
    weight_decay: float = 0.0
    grad_clip: float = 1.0
    lora_rank: int | None = None
    train_backbone: bool = False
    ablation: str = "none"
    seed: int = 0
    val_fraction: float = 0.1
    val_every: int = 1000
    val_samples: int | None = None
    save_every: int = 5000
    log_every: int = 10
    augment: bool = True
    num_workers: int = 2
    device: str = "auto"
    tokenizer: str | None = None
    pretrained: dict[str, str] = field(default_factory=dict)
    index_cache: str | None = "~/.cache/audio-vla/index"

    def __post_init__(self) -> None:
        if not self.data:
            raise ConfigError("training needs data: one or more bag globs")
        for key in ("steps", "batch_size", "log_every"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key} must be >= 1, got {getattr(self, key)}")
        for key in ("val_every", "save_every", "warmup_steps", "num_workers"):
            if getattr(self, key) < 0:
                raise ConfigError(f"{key} must be >= 0, got {getattr(self, key)}")
        if not 0.0 < self.lr or not 0.0 <= self.min_lr <= self.lr:
            raise ConfigError(f"need 0 < lr and 0 <= min_lr <= lr, got {self.lr}, {self.min_lr}")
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


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# field type -> check of a YAML value for it
_SCALARS: dict[type, Callable[[Any], bool]] = {
    int: _is_int,
    float: lambda v: _is_int(v) or isinstance(v, float),
    bool: lambda v: isinstance(v, bool),
    str: lambda v: isinstance(v, str),
    type(None): lambda v: v is None,
}


def _coerce(key: str, tp: Any, value: Any, where: str) -> Any:
    """``value`` checked against the field type; a list becomes a tuple, an int a float."""
    origin = get_origin(tp)
    if origin is tuple:
        items = [value] if isinstance(value, str) else value
        if isinstance(items, list | tuple) and all(isinstance(v, str) for v in items):
            return tuple(items)
    elif origin is dict:
        if isinstance(value, dict) and all(isinstance(v, str) for v in value.values()):
            return {str(k): v for k, v in value.items()}
    else:
        for option in get_args(tp) or (tp,):
            if _SCALARS[option](value):
                return float(value) if option is float else value
    expected = str(tp).replace("NoneType", "null").replace("<class '", "").replace("'>", "")
    raise ConfigError(f"{where}: {key} = {value!r} is not a valid {expected}")


def config_from_dict(data: Mapping[str, Any], where: str) -> TrainConfig:
    """A :class:`TrainConfig` from a mapping; unknown keys name the closest known one."""
    hints = get_type_hints(TrainConfig)
    known = [f.name for f in dataclasses.fields(TrainConfig)]
    values = {}
    for key, value in data.items():
        if key not in hints:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"{where}: unknown key {key!r}{hint}")
        values[key] = _coerce(str(key), hints[key], value, where)
    return TrainConfig(**values)


def parse_assignments(assignments: list[str]) -> dict[str, Any]:
    """``["steps=30", "data=[a, b]"]`` -> ``{"steps": 30, "data": ["a", "b"]}`` (YAML values)."""
    values = {}
    for item in assignments:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        try:
            values[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ConfigError(f"--set {item!r}: {e}") from e
    return values


def load_config(path: Path | None, overrides: Mapping[str, Any]) -> TrainConfig:
    """The YAML file at ``path`` (if any) with ``overrides`` on top."""
    data: dict[str, Any] = {}
    where = "command line"
    if path is not None:
        try:
            loaded = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as e:
            raise ConfigError(f"cannot read train config {path}: {e}") from e
        if loaded is not None and not isinstance(loaded, dict):
            raise ConfigError(f"{path}: a train config is a mapping of keys to values")
        data = dict(loaded or {})
        where = str(path)
    data.update(overrides)
    return config_from_dict(data, where)


def save_config(config: TrainConfig, path: Path) -> None:
    path.write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))
