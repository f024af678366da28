"""Model configuration: frozen dataclasses, the named presets, and a strict JSON round trip.

Every module of the model takes one of these as its only constructor argument. A component
whose ``pretrained`` is a local directory (or file, for the audio head) is loaded from there;
otherwise it is built from ``hf_config`` with random weights (tests, ``model info``).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, get_args, get_origin, get_type_hints

from audio_vla_core.errors import ConfigError

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
SIGLIP_MEAN = (0.5, 0.5, 0.5)
SIGLIP_STD = (0.5, 0.5, 0.5)


@dataclass(frozen=True)
class LoraSpec:
    """LoRA adapters (peft) on one component: rank, scaling and the sub-modules they wrap.

    ``target_modules`` is peft's: ``"all-linear"``, a regex, or module-name suffixes.
    """

    r: int = 32
    alpha: int = 16
    dropout: float = 0.0
    target_modules: tuple[str, ...] | str = "all-linear"

    def __post_init__(self) -> None:
        if self.r < 1:
            raise ConfigError(f"LoRA rank must be >= 1, got {self.r}")
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigError(f"LoRA dropout must be in [0, 1), got {self.dropout}")


@dataclass(frozen=True)
class TowerConfig:
    """One vision tower (a transformers ViT family) and which of its layers feeds the projector.

    ``feature_layer`` counts from the end like a Python index: -2 uses the output of the
    second-to-last block, as OpenVLA's fused DINOv2/SigLIP backbone does; later blocks are
    dropped at build time so they cost neither FLOPs nor parameters.
    """

    family: str
    hf_config: dict[str, Any] = field(default_factory=dict)
    pretrained: str | None = None
    feature_layer: int = -2
    mean: tuple[float, float, float] = SIGLIP_MEAN
    std: tuple[float, float, float] = SIGLIP_STD

    def __post_init__(self) -> None:
        if self.feature_layer >= 0:
            raise ConfigError(f"tower {self.family}: feature_layer counts from the end (-1, -2)")


@dataclass(frozen=True)
class VisionConfig:
    """The cameras, the image size all towers see, and the towers (features concatenated)."""

    towers: tuple[TowerConfig, ...]
    cameras: tuple[str, ...] = ("third_person", "wrist")
    image_size: int = 224
    patch_size: int = 14
    lora: LoraSpec | None = LoraSpec()

    def __post_init__(self) -> None:
        if not self.towers or not self.cameras:
            raise ConfigError("vision needs at least one tower and one camera")
        if self.image_size % self.patch_size:
            raise ConfigError(
                f"image_size {self.image_size} is not a multiple of patch_size {self.patch_size}"
            )

    @property
    def tokens_per_image(self) -> int:
        return (self.image_size // self.patch_size) ** 2


@dataclass(frozen=True)
class AudioHeadConfig:
    """AudioCLIP's ESResNeXt-FBSP audio head. The defaults are AudioCLIP's own architecture.

    ``hop_length``/``win_length`` only change the framing, not the weights, so a pretrained
    head can run with Audio-VLA's shorter window (1024) and hop (256).
    """

    n_fft: int = 2048
    hop_length: int = 561
    win_length: int = 1654
    normalized: bool = True
    stem_width: int = 64
    blocks: tuple[int, int, int, int] = (3, 4, 6, 3)
    planes: tuple[int, int, int, int] = (64, 128, 256, 512)
    groups: int = 32
    width_per_group: int = 4
    embed_dim: int = 1024

    def __post_init__(self) -> None:
        if self.win_length > self.n_fft:
            raise ConfigError(f"win_length {self.win_length} exceeds n_fft {self.n_fft}")
        if self.hop_length < 1:
            raise ConfigError(f"hop_length must be >= 1, got {self.hop_length}")
        if len(self.blocks) != 4 or len(self.planes) != 4:
            raise ConfigError("the ResNeXt trunk has exactly four stages (blocks, planes)")

    @property
    def bins(self) -> int:
        """One-sided frequency bins of the FBSP projection (1025 for n_fft 2048)."""
        return self.n_fft // 2 + 1


@dataclass(frozen=True)
class AudioConfig:
    """Contact audio: a chunk of ``samples`` per channel per control step, one token per channel."""

    head: AudioHeadConfig = AudioHeadConfig(hop_length=256, win_length=1024)
    channels: int = 2
    samples: int = 1764
    sample_rate: int = 44100
    pretrained: str | None = None
    lora: LoraSpec = LoraSpec(target_modules=("conv1", "conv2", "conv3", "fc"))

    def __post_init__(self) -> None:
        if self.channels < 1 or self.samples < 1:
            raise ConfigError("audio needs at least one channel and one sample per step")
        if self.lora.r % self.head.groups:
            raise ConfigError(
                f"audio LoRA rank {self.lora.r} must be a multiple of the trunk's groups "
                f"{self.head.groups} (peft's grouped-convolution LoRA)"
            )


@dataclass(frozen=True)
class LlmConfig:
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
    max_language_tokens: int = 64
    prompt: str = "In: What action should the robot take to {instruction}?\nOut:"

    def __post_init__(self) -> None:
        if "{instruction}" not in self.prompt:
            raise ConfigError("llm.prompt must contain '{instruction}'")

    @property
    def tokenizer_path(self) -> str | None:
        return self.tokenizer or self.pretrained


@dataclass(frozen=True)
class ModelConfig:
    """The whole Audio-VLA policy.

    ``vision_only`` and ``audio_lora=False`` are the paper's two ablations: no audio tokens at
    all, and a frozen audio encoder (no LoRA, BatchNorm statistics fixed).
    """

    name: str
    vision: VisionConfig
    audio: AudioConfig
    llm: LlmConfig
    proprio_dim: int = 7
    action_dim: int = 7
    chunk_size: int = 25
    vision_only: bool = False
    audio_lora: bool = True

    def __post_init__(self) -> None:
        for key in ("proprio_dim", "action_dim", "chunk_size"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key} must be >= 1, got {getattr(self, key)}")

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
        """Strict inverse of :meth:`to_dict`: unknown or missing keys are a ConfigError."""
        return _build(cls, data, "model")


def _build(cls: type, data: Any, where: str) -> Any:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected an object, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)}")
    hints = get_type_hints(cls)
    kwargs = {key: _convert(hints[key], value, f"{where}.{key}") for key, value in data.items()}
    try:
        return cls(**kwargs)
    except TypeError as e:
        raise ConfigError(f"{where}: {e}") from e


def _convert(tp: Any, value: Any, where: str) -> Any:
    for candidate in (tp, *get_args(tp)):
        if dataclasses.is_dataclass(candidate) and isinstance(value, dict):
            return _build(candidate, value, where)
        if get_origin(candidate) is tuple and isinstance(value, list):
            inner = get_args(candidate)[0]
            return tuple(_convert(inner, v, f"{where}[{i}]") for i, v in enumerate(value))
    return value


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
