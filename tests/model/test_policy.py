"""Inference: ``Policy.from_checkpoint(...).predict(observation)`` in robot units, batching,
observation validation and bf16 autocast."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch
from model_testdata import HIGH, LOW

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.checkpoint import save_checkpoint
from audio_vla_core.model.config import preset
from audio_vla_core.model.errors import ModelError, ObservationError
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.policy import Policy


@pytest.fixture
def policy(tmp_path: Path, make_model, tokenizer) -> Policy:
    save_checkpoint(make_model(), tmp_path / "ckpt", tokenizer=tokenizer)
    return Policy.from_checkpoint(tmp_path / "ckpt", "cpu")


def test_predict_returns_a_chunk_in_robot_units(policy: Policy, make_observation) -> None:
    chunk = policy.predict(make_observation(0, size=(480, 640)))
    assert chunk.shape == (25, 7) and chunk.dtype == np.float32
    assert np.all(chunk >= LOW) and np.all(chunk <= HIGH)
    assert chunk.std(axis=0).max() > 0


def test_batch_equals_single_predictions(policy: Policy, make_observation) -> None:
    observations = [make_observation(0, "pour water"),
                    make_observation(1, "pick up the blue cup and place it on the plate")]
    batch = policy.predict_batch(observations)
    singles = np.stack([policy.predict(o) for o in observations])
    assert batch.shape == (2, 25, 7)
    np.testing.assert_allclose(batch, singles, atol=1e-5)
    assert not np.allclose(batch[0], batch[1])


@pytest.mark.parametrize(("change", "message"), [
    (dict(images={"third_person": np.zeros((48, 64, 3), np.uint8)}), r"expects \['third_person'"),
    (dict(audio=np.zeros((1, 1764), np.float32)), r"float32 \[channels, samples\] = \[2, 1764\]"),
    (dict(audio=np.zeros((2, 1764), np.float64)), "got float64"),
    (dict(audio=None), "got NoneType"),
    (dict(proprio=np.zeros(6, np.float32)), "proprio must be 7 finite values"),
    (dict(proprio=np.full(7, np.nan, np.float32)), "proprio must be 7 finite values"),
    (dict(instruction="  "), "non-empty instruction"),
])
def test_bad_observations_are_rejected(policy: Policy, make_observation, change,
                                       message: str) -> None:
    bad = dataclasses.replace(make_observation(0), **change)
    with pytest.raises(ObservationError, match=message):
        policy.predict(bad)


def test_vision_only_policy_needs_no_audio(make_model, make_observation, tokenizer) -> None:
    policy = Policy(make_model(preset("tiny", vision_only=True)), tokenizer)
    chunk = policy.predict(dataclasses.replace(make_observation(0), audio=None))
    assert chunk.shape == (25, 7)


def test_bf16_autocast_keeps_audio_and_bounds_in_float32(make_model, make_observation,
                                                         tokenizer) -> None:
    observation = make_observation(0)
    reference = Policy(make_model(), tokenizer).predict(observation)
    policy = Policy(make_model(), tokenizer, bf16=True)
    model = policy.model
    assert model.llm.embed_tokens.weight.dtype == torch.bfloat16
    assert model.audio.fbsp.m.dtype == torch.float32
    assert model.normalizer.action_min.dtype == torch.float32
    chunk = policy.predict(observation)
    assert chunk.dtype == np.float32
    assert np.all(np.abs(chunk - reference) <= 0.05 * (HIGH - LOW) + 1e-6)


def test_policy_needs_normalisation_statistics(tokenizer) -> None:
    with pytest.raises(ModelError, match="not set"):
        Policy(AudioVlaModel(preset("tiny")), tokenizer)


def test_tokenizer_must_fit_the_vocabulary(make_model, tokenizer) -> None:
    tiny = preset("tiny")
    small_vocab = dataclasses.replace(tiny, llm=dataclasses.replace(
        tiny.llm, hf_config={**tiny.llm.hf_config, "vocab_size": 8}))
    with pytest.raises(ConfigError, match=f"tokenizer has {len(tokenizer)} tokens, the "
                                          "backbone only 8"):
        Policy(make_model(small_vocab), tokenizer)
