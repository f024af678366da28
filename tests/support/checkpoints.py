"""Small real checkpoints for tests: a word-level tokenizer and a tiny-preset Audio-VLA model
with the Piper's joint limits as normalisation bounds, in the project's checkpoint layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np

WORDS = (
    "In : What action should the robot take to ? Out pick up the red blue cup place it on "
    "plate pour water open close gripper wipe table scoop oatmeal erase whiteboard"
).split()
# The Piper's joint limits (rad) and gripper stroke (m).
LOW = np.array([-2.618, 0.0, -2.967, -1.745, -1.22, -2.094, 0.0], dtype=np.float32)
HIGH = np.array([2.618, 3.14, 0.0, 1.745, 1.22, 2.094, 0.07], dtype=np.float32)


def build_tokenizer(path: Path) -> Path:
    """A Llama-like tokenizer directory (BOS prepended) built with the tokenizers library."""
    from tokenizers import Tokenizer, models, pre_tokenizers, processors
    from transformers import PreTrainedTokenizerFast

    vocab = {"<unk>": 0, "<s>": 1, "</s>": 2}
    for word in WORDS:
        vocab.setdefault(word, len(vocab))
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    tok.post_processor = processors.TemplateProcessing(single="<s> $A", special_tokens=[("<s>", 1)])
    PreTrainedTokenizerFast(
        tokenizer_object=tok, bos_token="<s>", eos_token="</s>", unk_token="<unk>"
    ).save_pretrained(str(path))
    return path


def tiny_checkpoint(path: Path, seed: int = 0) -> Path:
    import torch

    from audio_vla_core.model.checkpoint import save_checkpoint
    from audio_vla_core.model.config import preset
    from audio_vla_core.model.modeling import AudioVlaModel
    from audio_vla_core.model.normalization import NormStats
    from audio_vla_core.model.tokenizer import load_tokenizer

    torch.manual_seed(seed)
    model = AudioVlaModel(preset("tiny"))
    model.normalizer.set_stats(
        NormStats(action_min=LOW, action_max=HIGH, proprio_min=LOW, proprio_max=HIGH)
    )
    tokenizer = load_tokenizer(build_tokenizer(path.parent / f"{path.name}-tokenizer"))
    return save_checkpoint(model, path, tokenizer=tokenizer)
