"""The instruction tokenizer: a transformers fast tokenizer from a local directory."""
from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import torch
from transformers import AutoTokenizer, PreTrainedTokenizerBase

from audio_vla_core.model.config import LlmConfig
from audio_vla_core.model.errors import CheckpointError, ObservationError, cause

log = logging.getLogger(__name__)


def load_tokenizer(path: str | Path) -> PreTrainedTokenizerBase:
    """A tokenizer saved with ``save_pretrained`` (tokenizer.json etc.); never downloads."""
    try:
        found = Path(path, "tokenizer_config.json").is_file()
    except OSError as e:
        raise CheckpointError(f"cannot read tokenizer {path}: {e.strerror}") from e
    if not found:
        raise CheckpointError(f"no tokenizer in {path} (expected tokenizer_config.json)")
    try:
        return AutoTokenizer.from_pretrained(str(path), local_files_only=True)
    except Exception as e:  # the tokenizers library raises a bare Exception for a damaged file
        raise CheckpointError(f"tokenizer {path} is damaged or incomplete ({cause(e)})") from e


def encode_instructions(tokenizer: PreTrainedTokenizerBase, instructions: Sequence[str],
                        config: LlmConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """Prompted instructions -> ``input_ids [B, L]`` and ``mask [B, L]`` (True = real token).

    Shorter prompts are left-padded; the model derives positions from the mask, so padding
    does not change a sample's actions. Prompts longer than ``max_language_tokens`` are cut
    at the end, with a warning.
    """
    if any(not isinstance(text, str) or not text.strip() for text in instructions):
        raise ObservationError("every observation needs a non-empty instruction string")
    prompts = [config.prompt.format(instruction=text.strip()) for text in instructions]
    encoded = tokenizer(prompts, add_special_tokens=True)["input_ids"]
    limit = config.max_language_tokens
    if any(len(ids) > limit for ids in encoded):
        log.warning("instruction cut to %d tokens: %r", limit, max(prompts, key=len))
    encoded = [ids[:limit] for ids in encoded]
    length = max(len(ids) for ids in encoded)
    input_ids = torch.zeros(len(encoded), length, dtype=torch.long)
    mask = torch.zeros(len(encoded), length, dtype=torch.bool)
    for row, ids in enumerate(encoded):
        input_ids[row, length - len(ids):] = torch.tensor(ids, dtype=torch.long)
        mask[row, length - len(ids):] = True
    return input_ids, mask
