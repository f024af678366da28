"""Fixtures for the model tests: a tiny word-level tokenizer, tiny models, random observations."""
from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch
from tokenizers import Tokenizer, models, pre_tokenizers, processors
from transformers import PreTrainedTokenizerFast

from audio_vla_core.model.config import ModelConfig, preset
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.observation import Observation
from audio_vla_core.model.tokenizer import load_tokenizer

# The helper modules beside this file (as the top-level conftest does for tests/support).
sys.path.insert(0, str(Path(__file__).parent))
from model_testdata import HIGH, LOW, STATS, WORDS  # noqa: E402


@pytest.fixture(scope="session")
def tokenizer_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A Llama-like tokenizer directory (BOS prepended) built with the tokenizers library."""
    vocab = {"<unk>": 0, "<s>": 1, "</s>": 2}
    for word in WORDS:
        vocab.setdefault(word, len(vocab))
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    tok.post_processor = processors.TemplateProcessing(single="<s> $A",
                                                       special_tokens=[("<s>", 1)])
    path = tmp_path_factory.mktemp("tokenizer")
    PreTrainedTokenizerFast(tokenizer_object=tok, bos_token="<s>", eos_token="</s>",
                            unk_token="<unk>").save_pretrained(str(path))
    return path


@pytest.fixture(scope="session")
def tokenizer(tokenizer_dir: Path):
    return load_tokenizer(tokenizer_dir)


@pytest.fixture
def make_model() -> Callable[..., AudioVlaModel]:
    """``make_model(config=None, seed=0)``: a tiny model with the Piper's limits as bounds."""

    def _make(config: ModelConfig | None = None, seed: int = 0) -> AudioVlaModel:
        torch.manual_seed(seed)
        model = AudioVlaModel(config or preset("tiny"))
        model.normalizer.set_stats(STATS)
        return model

    return _make


@pytest.fixture
def make_observation() -> Callable[..., Observation]:
    """``make_observation(seed, instruction=..., size=(48, 64))``: a random in-range observation."""

    def _make(seed: int = 0, instruction: str = "pick up the red cup",
              size: tuple[int, int] = (48, 64)) -> Observation:
        rng = np.random.default_rng(seed)
        images = {cam: rng.integers(0, 256, (*size, 3), dtype=np.uint8)
                  for cam in ("third_person", "wrist")}
        audio = rng.uniform(-0.5, 0.5, (2, 1764)).astype(np.float32)
        proprio = rng.uniform(LOW, HIGH).astype(np.float32)
        return Observation(images=images, audio=audio, proprio=proprio, instruction=instruction)

    return _make
