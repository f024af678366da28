"""The run's tokenizer for presets without one: a word-level tokenizer of the instructions."""

from __future__ import annotations

import pytest

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import preset
from audio_vla_core.model.tokenizer import load_tokenizer
from audio_vla_core.training.tokenizer import run_tokenizer, word_tokenizer


def test_known_words_get_ids_unknown_words_unk_and_bos_comes_first(tmp_path):
    tok = word_tokenizer(["pick up the red cup"], vocab_size=64)
    ids = tok("pick up the green cup")["input_ids"]
    assert ids[0] == tok.bos_token_id and ids.count(tok.unk_token_id) == 1 and len(ids) == 6
    tok.save_pretrained(str(tmp_path))
    assert load_tokenizer(tmp_path)("pick up the red cup")["input_ids"] == tok(
        "pick up the red cup")["input_ids"]


def test_the_tiny_preset_gets_the_prompt_words_too():
    tok = run_tokenizer(preset("tiny"), None, ["wipe the table"])
    text = preset("tiny").llm.prompt.format(instruction="wipe the table")
    assert tok.unk_token_id not in tok(text)["input_ids"]


def test_too_many_words_for_the_vocabulary_is_an_error():
    with pytest.raises(ConfigError, match="more than the preset's vocabulary of 8"):
        word_tokenizer(["one two three four five six"], vocab_size=8)
