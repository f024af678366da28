"""The instruction tokenizer of a run: the configured or pretrained one, else (for presets
without one, such as ``tiny``) a word-level tokenizer built from the prompt and the
instructions. It is saved in every checkpoint, so the policy tokenizes as training did."""

from __future__ import annotations

import re
from collections.abc import Iterable

from tokenizers import Tokenizer, models, pre_tokenizers, processors
from transformers import PreTrainedTokenizerBase, PreTrainedTokenizerFast

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.tokenizer import load_tokenizer

SPECIALS = ("<unk>", "<s>", "</s>")
_WORDS = re.compile(r"\w+|[^\w\s]")  # what the Whitespace pre-tokenizer splits into


def word_tokenizer(texts: Iterable[str], vocab_size: int) -> PreTrainedTokenizerFast:
    """Llama-like (BOS first, unknown words -> ``<unk>``) over the words of ``texts``."""
    vocab = {token: i for i, token in enumerate(SPECIALS)}
    for text in texts:
        for word in _WORDS.findall(text):
            vocab.setdefault(word, len(vocab))
    if len(vocab) > vocab_size:
        raise ConfigError(f"the instructions use {len(vocab)} distinct words, more than the "
                          f"preset's vocabulary of {vocab_size}; give a tokenizer")
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    tok.post_processor = processors.TemplateProcessing(single="<s> $A",
                                                       special_tokens=[("<s>", 1)])
    return PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="<unk>", bos_token="<s>",
                                   eos_token="</s>")


def run_tokenizer(config: ModelConfig, path: str | None,
                  instructions: Iterable[str]) -> PreTrainedTokenizerBase:
    """``path``, else the model's tokenizer path, else a word tokenizer of the instructions."""
    source = path or config.llm.tokenizer_path
    if source:
        return load_tokenizer(source)
    vocab = int(config.llm.hf_config.get("vocab_size", 32000))
    return word_tokenizer([config.llm.prompt, *instructions], vocab)
