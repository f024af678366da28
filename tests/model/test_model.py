"""The assembled model: shapes, range, what trains, the two ablations, loss, and overfitting."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from model_testdata import HIGH, LOW

from audio_vla_core.model.config import preset
from audio_vla_core.model.errors import ModelError
from audio_vla_core.model.lora import is_lora_parameter
from audio_vla_core.model.modeling import AudioVlaModel, masked_l1
from audio_vla_core.model.normalization import Normalizer, NormStats
from audio_vla_core.model.observation import collate

CPU = torch.device("cpu")
INSTRUCTIONS = ("pick up the red cup", "pour water", "open the gripper", "wipe the table")


@pytest.fixture
def batch(make_observation, tokenizer):
    observations = [make_observation(i, INSTRUCTIONS[i]) for i in range(4)]
    return collate(observations, preset("tiny"), tokenizer, CPU)


def _names(model: AudioVlaModel) -> set[str]:
    """Parameter names with peft's wrapping undone, adapters left out."""
    return {n.replace(".base_layer", "") for n, _ in model.named_parameters()
            if not is_lora_parameter(n)}


def _trainable(model: AudioVlaModel) -> set[str]:
    return {n for n, p in model.named_parameters() if p.requires_grad}


def test_actions_have_chunk_shape_and_range(make_model, batch) -> None:
    model = make_model().eval()
    with torch.no_grad():
        embeds, mask = model.embed(batch)
        actions = model(batch)
    language = batch.input_ids.shape[1]
    assert embeds.shape == (4, language + 2 * 64 + 2 + 1 + 25 * 7, 64)
    assert mask.shape == embeds.shape[:2] and mask[:, language:].all()
    assert actions.shape == (4, 25, 7)
    assert actions.abs().max() <= 1.0 and actions.std() > 0


def test_only_adapters_projectors_and_heads_train(make_model) -> None:
    trainable = _trainable(make_model())
    frozen_bases = ("vision.towers.", "llm.", "audio.")
    assert all(is_lora_parameter(n) for n in trainable if n.startswith(frozen_bases))
    assert any(n.startswith("audio.layer2.") and is_lora_parameter(n) for n in trainable)
    assert not any(n.startswith("audio.fbsp.") for n in trainable)
    heads = {n.split(".")[0] for n in trainable if not n.startswith(frozen_bases)}
    assert heads == {"vision_projector", "audio_projector", "proprio_projector",
                     "action_queries", "action_head"}


def test_train_base_trains_every_backbone_weight_and_adapts_nothing_else(make_model) -> None:
    base, full = make_model(), make_model(_with_train_base(preset("tiny")))
    llm = {n for n in _names(full) if n.startswith("llm.")}
    assert llm <= _trainable(full) and not any(is_lora_parameter(n) for n in llm)
    assert _trainable(full) - llm == {n for n in _trainable(base) if not n.startswith("llm.")}


def _with_train_base(config):
    import dataclasses

    return dataclasses.replace(config, llm=dataclasses.replace(config.llm, train_base=True))


def test_vision_only_removes_the_audio_path_and_nothing_else(make_model, batch) -> None:
    full, ablated = make_model(), make_model(preset("tiny", vision_only=True))
    audio = {n for n in _names(full) if n.startswith(("audio.", "audio_projector."))}
    assert audio and _names(ablated) == _names(full) - audio
    assert _trainable(ablated) == {n for n in _trainable(full)
                                   if not n.startswith(("audio.", "audio_projector."))}
    batch.audio = None
    with torch.no_grad():
        embeds, _ = ablated.eval().embed(batch)
        assert ablated(batch).shape == (4, 25, 7)
    assert embeds.shape[1] == batch.input_ids.shape[1] + 128 + 1 + 175  # two audio tokens fewer


def _bn_stats(model: AudioVlaModel) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in model.state_dict().items()
            if k.startswith("audio.") and "running_" in k}


def _train_step(model: AudioVlaModel, batch) -> None:
    model.train()
    params = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.SGD(params, lr=1e-3)
    loss = model.loss(batch, torch.zeros(4, 25, 7))
    loss.backward()
    optimizer.step()


def test_audio_lora_off_freezes_exactly_the_audio_encoder(make_model, batch) -> None:
    full, ablated = make_model(), make_model(preset("tiny", audio_lora=False))
    assert _names(ablated) == _names(full)
    audio_adapters = {n for n in _trainable(full) if n.startswith("audio.")}
    assert audio_adapters and all(is_lora_parameter(n) for n in audio_adapters)
    assert _trainable(ablated) == _trainable(full) - audio_adapters
    for model, frozen in ((ablated, True), (full, False)):
        before = _bn_stats(model)
        _train_step(model, batch)
        after = _bn_stats(model)
        same = all(torch.equal(before[k], after[k]) for k in before)
        assert same is frozen, "a frozen encoder keeps, a LoRA encoder updates BN statistics"


def test_masked_l1_ignores_padding() -> None:
    pred = torch.zeros(1, 2, 7)
    target = torch.stack([torch.ones(7), 5 * torch.ones(7)])[None]
    assert masked_l1(pred, target, torch.tensor([[True, False]])).item() == 1.0
    assert masked_l1(pred, target, None).item() == 3.0


def test_normalizer_round_trip_clip_and_constant_dims() -> None:
    low, high = LOW.copy(), HIGH.copy()
    high[6] = low[6]  # a gripper that never moved
    norm = Normalizer(preset("tiny"))
    with pytest.raises(ModelError, match="not set"):
        norm.require()
    norm.set_stats(NormStats(low, high, low, high))
    x = torch.from_numpy(np.stack([low, high, (low + high) / 2]))
    unit = norm.actions(x)
    assert unit[0, :6].tolist() == [-1.0] * 6 and unit[1, :6].tolist() == [1.0] * 6
    assert unit[:, 6].tolist() == [0.0, 0.0, 0.0]
    torch.testing.assert_close(norm.unnormalize_actions(unit), x)
    assert norm.proprio(torch.from_numpy(high + 1.0)[None])[0, :6].tolist() == [1.0] * 6
    with pytest.raises(ModelError, match="shape"):
        norm.set_stats(NormStats(low[:6], high[:6], low, high))


def test_tiny_model_overfits_a_few_samples(make_model, batch) -> None:
    model = make_model().train()
    rng = np.random.default_rng(0)
    actions = torch.from_numpy(rng.uniform(LOW, HIGH, (4, 25, 7)).astype(np.float32))
    optimizer = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=5e-3)
    first = loss = model.loss(batch, actions)
    for _ in range(150):
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        loss = model.loss(batch, actions)
        if loss < 0.1 * first:
            break
    assert loss.item() < 0.1 * first.item(), f"L1 {first.item():.3f} -> {loss.item():.3f}"
