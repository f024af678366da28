"""Model configuration: frozen dataclasses, the named presets, and a strict JSON round trip.

Every module of the model takes one of these as its only constructor argument. A component
whose ``pretrained`` is a local directory (or file, for the audio head) is loaded from there;
otherwise it is built from ``hf_config`` with random weights (tests, ``model info``). Every
value is checked on construction (types, ranges, and the constraints between fields that the
model's modules rely on), so a bad ``config.json`` fails here, naming the key.
"""
from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.fields import (
    COUNT,
    FRACTION,
    MAX_INT,
    POSITIVE,
    SIZE,
    Bounds,
    Checked,
    bounded,
    check_value,
    from_data,
    unknown_keys,
)

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
SIGLIP_MEAN = (0.5, 0.5, 0.5)
SIGLIP_STD = (0.5, 0.5, 0.5)


@dataclass(frozen=True)
class HfKey:
    """A transformers config key a component takes; ``required`` ones set its size."""

    tp: type
    bounds: Bounds
    required: bool = False


_SIZE_KEY = HfKey(int, SIZE, required=True)
_VIT_KEYS = {
    "hidden_size": _SIZE_KEY, "num_hidden_layers": _SIZE_KEY, "num_attention_heads": _SIZE_KEY,
    "patch_size": _SIZE_KEY, "image_size": HfKey(int, SIZE),
    "layer_norm_eps": HfKey(float, POSITIVE),
}
# The keys of ``hf_config`` per component. Without the required ones (and without a
# ``pretrained`` path) transformers would quietly build its default model: a 7 B Llama-2 or a
# ViT-B. Any other key is refused, so a typo is never passed on and ignored.
HF_KEYS: dict[str, dict[str, HfKey]] = {
    "llama": {
        "hidden_size": _SIZE_KEY, "intermediate_size": _SIZE_KEY, "num_hidden_layers": _SIZE_KEY,
        "num_attention_heads": _SIZE_KEY, "vocab_size": _SIZE_KEY,
        "num_key_value_heads": HfKey(int, SIZE), "max_position_embeddings": HfKey(int, SIZE),
        "rms_norm_eps": HfKey(float, POSITIVE), "rope_theta": HfKey(float, POSITIVE),
        "bos_token_id": HfKey(int, COUNT), "eos_token_id": HfKey(int, COUNT),
    },
    "dinov2": {**_VIT_KEYS, "mlp_ratio": HfKey(int, SIZE),
               "layerscale_value": HfKey(float, POSITIVE)},
    # SigLIP does not interpolate its position embeddings: image_size must be the input's.
    "siglip": {**_VIT_KEYS, "intermediate_size": _SIZE_KEY, "image_size": _SIZE_KEY},
}
TOWER_FAMILIES = ("dinov2", "siglip")


def _checked_hf_config(component: str, hf_config: dict[str, Any],
                      pretrained: str | None) -> dict[str, Any]:
    """``hf_config`` checked against :data:`HF_KEYS`, with integers given for floats as floats
    (transformers' configs refuse an int where they declare a float)."""
    keys = HF_KEYS[component]
    problem = unknown_keys(hf_config, list(keys))
    if problem:
        raise ConfigError(f"hf_config of {component}: {problem}")
    missing = [k for k, key in keys.items() if key.required and k not in hf_config]
    if missing and pretrained is None:
        raise ConfigError(f"hf_config of {component} lacks {', '.join(missing)}: the model's "
                          "sizes are needed unless pretrained names a local model")
    for name, value in hf_config.items():
        check_value(f"hf_config.{name}", keys[name].tp, value, keys[name].bounds)
    values = {k: float(v) if keys[k].tp is float else v for k, v in hf_config.items()}
    hidden, heads = values.get("hidden_size"), values.get("num_attention_heads")
    if hidden and heads and hidden % heads:
        raise ConfigError(f"hf_config.hidden_size {hidden} is not a multiple of "
                          f"num_attention_heads {heads}")
    return values


def _optional_text(**values: str | None) -> None:
    for name, value in values.items():
        if value is not None and not value.strip():
            raise ConfigError(f"{name} must not be empty (null: none)")


@dataclass(frozen=True)
class LoraSpec(Checked):
    """LoRA adapters (peft) on one component: rank, scaling and the sub-modules they wrap.

    ``target_modules`` is peft's: ``"all-linear"``, a regex, or module-name suffixes.
    """

    r: int = bounded(SIZE, 32)
    alpha: int = bounded(SIZE, 16)
    dropout: float = bounded(FRACTION, 0.0)
    target_modules: tuple[str, ...] | str = "all-linear"

    def check(self) -> None:
        targets = self.target_modules
        if isinstance(targets, tuple):
            if not targets or not all(t.strip() for t in targets):
                raise ConfigError("target_modules must list one or more module names")
        elif targets != "all-linear":
            try:
                re.compile(targets)
            except (re.error, RecursionError, OverflowError) as e:
                raise ConfigError(f"target_modules {targets!r} is not a valid regex: {e}") from e


@dataclass(frozen=True)
class TowerConfig(Checked):
    """One vision tower (a transformers ViT family) and which of its layers feeds the projector.

    ``feature_layer`` counts from the end like a Python index: -2 uses the output of the
    second-to-last block, as OpenVLA's fused DINOv2/SigLIP backbone does; later blocks are
    dropped at build time so they cost neither FLOPs nor parameters.
    """

    family: str
    hf_config: dict[str, Any] = field(default_factory=dict)
    pretrained: str | None = None
    feature_layer: int = bounded(Bounds(-MAX_INT, -1), -2)
    mean: tuple[float, float, float] = SIGLIP_MEAN
    std: tuple[float, float, float] = bounded(POSITIVE, SIGLIP_STD)

    def check(self) -> None:
        if self.family not in TOWER_FAMILIES:
            raise ConfigError(f"unknown vision tower family {self.family!r}; "
                              f"known: {', '.join(TOWER_FAMILIES)}")
        _optional_text(pretrained=self.pretrained)
        hf = _checked_hf_config(self.family, self.hf_config, self.pretrained)
        object.__setattr__(self, "hf_config", hf)
        layers = hf.get("num_hidden_layers")
        if layers is not None and self.pretrained is None and -self.feature_layer > layers:
            raise ConfigError(f"feature_layer {self.feature_layer} is deeper than the "
                              f"{layers} blocks of hf_config.num_hidden_layers")
        image, patch = hf.get("image_size"), hf.get("patch_size")
        if image is not None and patch is not None and image < patch:
            raise ConfigError(f"hf_config.image_size {image} is smaller than one patch ({patch})")


@dataclass(frozen=True)
class VisionConfig(Checked):
    """The cameras, the image size all towers see, and the towers (features concatenated)."""

    towers: tuple[TowerConfig, ...]
    cameras: tuple[str, ...] = ("third_person", "wrist")
    image_size: int = bounded(SIZE, 224)
    patch_size: int = bounded(SIZE, 14)
    lora: LoraSpec | None = LoraSpec()

    def check(self) -> None:
        if not self.towers or not self.cameras:
            raise ConfigError("towers and cameras must not be empty")
        if not all(c.strip() for c in self.cameras) or len(set(self.cameras)) < len(self.cameras):
            raise ConfigError(f"cameras must be distinct non-empty names, got {list(self.cameras)}")
        if self.image_size % self.patch_size:
            raise ConfigError(
                f"image_size {self.image_size} is not a multiple of patch_size {self.patch_size}"
            )
        for i, tower in enumerate(self.towers):
            image = tower.hf_config.get("image_size")
            if tower.family == "siglip" and tower.pretrained is None and image != self.image_size:
                raise ConfigError(f"towers[{i}].hf_config.image_size {image} is not image_size "
                                  f"{self.image_size} (SigLIP's position embeddings are fixed)")

    @property
    def tokens_per_image(self) -> int:
        return (self.image_size // self.patch_size) ** 2


@dataclass(frozen=True)
class AudioHeadConfig(Checked):
    """AudioCLIP's ESResNeXt-FBSP audio head. The defaults are AudioCLIP's own architecture.

    ``hop_length``/``win_length`` only change the framing, not the weights, so a pretrained
    head can run with Audio-VLA's shorter window (1024) and hop (256). ``n_fft`` >= 4 gives
    the three frequency bands the trunk's input channels are at least one bin each.
    """

    n_fft: int = bounded(Bounds(4, MAX_INT), 2048)
    hop_length: int = bounded(SIZE, 561)
    win_length: int = bounded(SIZE, 1654)
    normalized: bool = True
    stem_width: int = bounded(SIZE, 64)
    blocks: tuple[int, int, int, int] = bounded(SIZE, (3, 4, 6, 3))
    planes: tuple[int, int, int, int] = bounded(SIZE, (64, 128, 256, 512))
    groups: int = bounded(SIZE, 32)
    width_per_group: int = bounded(SIZE, 4)
    embed_dim: int = bounded(SIZE, 1024)

    def check(self) -> None:
        if self.win_length > self.n_fft:
            raise ConfigError(f"win_length {self.win_length} exceeds n_fft {self.n_fft}")
        narrow = [p for p in self.planes if p * self.width_per_group < 64]
        if narrow:
            raise ConfigError(f"planes {narrow[0]} x width_per_group {self.width_per_group} is "
                              "under 64: the stage's grouped convolution would have no channels")

    @property
    def bins(self) -> int:
        """One-sided frequency bins of the FBSP projection (1025 for n_fft 2048)."""
        return self.n_fft // 2 + 1


@dataclass(frozen=True)
class AudioConfig(Checked):
    """Contact audio: a chunk of ``samples`` per channel per control step, one token per channel."""

    head: AudioHeadConfig = AudioHeadConfig(hop_length=256, win_length=1024)
    channels: int = bounded(SIZE, 2)
    samples: int = bounded(SIZE, 1764)
    sample_rate: int = bounded(SIZE, 44100)
    pretrained: str | None = None
    lora: LoraSpec = LoraSpec(target_modules=("conv1", "conv2", "conv3", "fc"))

    def check(self) -> None:
        _optional_text(pretrained=self.pretrained)
        if self.lora.r % self.head.groups:
            raise ConfigError(
                f"audio LoRA rank {self.lora.r} must be a multiple of the trunk's groups "
                f"{self.head.groups} (peft's grouped-convolution LoRA)"
            )


@dataclass(frozen=True)
class LlmConfig(Checked):
    """The Llama backbone, its tokenizer and the prompt the instruction is wrapped in.

    ``tokenizer`` defaults to the ``pretrained`` directory. ``train_base`` trains the
    backbone's own weights instead of freezing them under LoRA: for a backbone learnt from
    scratch (``tiny`` on a small dataset), whose random weights are not worth keeping.
    """

    hf_config: dict[str, Any] = field(default_factory=dict)
    pretrained: str | None = None
    tokenizer: str | None = None
    lora: LoraSpec | None = LoraSpec()
    train_base: bool = False
    max_language_tokens: int = bounded(SIZE, 64)
    prompt: str = "In: What action should the robot take to {instruction}?\nOut:"

    def check(self) -> None:
        _optional_text(pretrained=self.pretrained, tokenizer=self.tokenizer)
        if "{instruction}" not in self.prompt:
            raise ConfigError("prompt must contain '{instruction}'")
        try:
            self.prompt.format(instruction="")
        except (KeyError, IndexError, ValueError) as e:
            raise ConfigError(f"prompt {self.prompt!r} has braces other than {{instruction}} "
                              f"(double them to keep one): {e}") from e
        hf = _checked_hf_config("llama", self.hf_config, self.pretrained)
        object.__setattr__(self, "hf_config", hf)
        heads = hf.get("num_attention_heads")
        kv_heads = hf.get("num_key_value_heads", heads)
        if heads and kv_heads and heads % kv_heads:
            raise ConfigError(f"hf_config.num_attention_heads {heads} is not a multiple of "
                              f"num_key_value_heads {kv_heads}")
        if heads and hf.get("hidden_size", 0) // heads % 2:
            raise ConfigError(f"hf_config: hidden_size / num_attention_heads = "
                              f"{hf['hidden_size'] // heads} must be even (rotary embeddings)")
        vocab = hf.get("vocab_size")
        for key in ("bos_token_id", "eos_token_id"):
            if vocab is not None and hf.get(key, 0) >= vocab:
                raise ConfigError(f"hf_config.{key} {hf[key]} is outside vocab_size {vocab}")

    @property
    def tokenizer_path(self) -> str | None:
        return self.tokenizer or self.pretrained


@dataclass(frozen=True)
class ModelConfig(Checked):
    """The whole Audio-VLA policy.

    ``vision_only`` and ``audio_lora=False`` are the paper's two ablations: no audio tokens at
    all, and a frozen audio encoder (no LoRA, BatchNorm statistics fixed).
    """

    name: str
    vision: VisionConfig
    audio: AudioConfig
    llm: LlmConfig
    proprio_dim: int = bounded(SIZE, 7)
    action_dim: int = bounded(SIZE, 7)
    chunk_size: int = bounded(SIZE, 25)
    vision_only: bool = False
    audio_lora: bool = True

    def check(self) -> None:
        if not self.name.strip():
            raise ConfigError("name must not be empty")

    @property
    def action_tokens(self) -> int:
        """K*D empty action embeddings, decoded in one parallel forward."""
        return self.chunk_size * self.action_dim

    @property
    def audio_tokens(self) -> int:
        return 0 if self.vision_only else self.audio.channels

    def non_language_tokens(self) -> int:
        """Tokens after the instruction: vision, audio, proprio and actions."""
        vision = len(self.vision.cameras) * self.vision.tokens_per_image
        return vision + self.audio_tokens + 1 + self.action_tokens

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any) -> ModelConfig:
        """Strict inverse of :meth:`to_dict`: every key must be there, with a value of its
        type and range; anything else is a ConfigError naming the key's path."""
        return from_data(cls, data, "model", complete=True)


def _paper() -> ModelConfig:
    """Llama-2-7B, DINOv2 ViT-L/14 + SigLIP so400m/14 at 224 px, AudioCLIP's head, K=25, D=7."""
    dinov2 = TowerConfig(
        family="dinov2",
        hf_config=dict(
            hidden_size=1024, num_hidden_layers=24, num_attention_heads=16, mlp_ratio=4,
            patch_size=14, image_size=518, layerscale_value=1.0,
        ),
        mean=IMAGENET_MEAN,
        std=IMAGENET_STD,
    )
    siglip = TowerConfig(
        family="siglip",
        hf_config=dict(
            hidden_size=1152, intermediate_size=4304, num_hidden_layers=27,
            num_attention_heads=16, patch_size=14, image_size=224,
        ),
    )
    llama2_7b = dict(
        hidden_size=4096, intermediate_size=11008, num_hidden_layers=32, num_attention_heads=32,
        num_key_value_heads=32, vocab_size=32000, max_position_embeddings=4096,
        rms_norm_eps=1e-5, bos_token_id=1, eos_token_id=2,
    )
    return ModelConfig(
        name="paper",
        vision=VisionConfig(towers=(dinov2, siglip)),
        audio=AudioConfig(),
        llm=LlmConfig(hf_config=llama2_7b),
    )


def _tiny() -> ModelConfig:
    """The paper's code path at toy sizes: CPU tests, the simulator demo, benchmarks."""
    lora = LoraSpec(r=4, alpha=8)
    vit = dict(hidden_size=32, num_hidden_layers=3, num_attention_heads=2, patch_size=14,
               image_size=112)
    towers = (
        TowerConfig(family="dinov2", hf_config=dict(vit, mlp_ratio=2), mean=IMAGENET_MEAN,
                    std=IMAGENET_STD),
        TowerConfig(family="siglip", hf_config=dict(vit, intermediate_size=64)),
    )
    head = AudioHeadConfig(
        hop_length=256, win_length=1024, stem_width=8, blocks=(1, 1, 1, 1),
        planes=(8, 16, 32, 64), groups=4, width_per_group=8, embed_dim=64,
    )
    llm = dict(hidden_size=64, intermediate_size=128, num_hidden_layers=2, num_attention_heads=4,
               num_key_value_heads=4, vocab_size=512, max_position_embeddings=1024,
               bos_token_id=1, eos_token_id=2)
    return ModelConfig(
        name="tiny",
        vision=VisionConfig(towers=towers, image_size=112, lora=lora),
        audio=AudioConfig(head=head, lora=dataclasses.replace(
            lora, target_modules=AudioConfig().lora.target_modules)),
        llm=LlmConfig(hf_config=llm, lora=lora, max_language_tokens=32),
    )


PRESETS: dict[str, Callable[[], ModelConfig]] = {"paper": _paper, "tiny": _tiny}


def preset(name: str, **overrides: Any) -> ModelConfig:
    """A named preset, with top-level fields replaced (e.g. ``vision_only=True``)."""
    try:
        config = PRESETS[name]()
    except KeyError:
        raise ConfigError(f"unknown model preset {name!r}; known: {', '.join(PRESETS)}") from None
    try:
        return dataclasses.replace(config, **overrides)
    except TypeError as e:
        raise ConfigError(f"preset {name}: {e}") from e
