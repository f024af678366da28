"""Vision towers: patch tokens only, feature layer, channel concatenation, local loading."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch
from transformers import Dinov2Config, Dinov2Model, SiglipConfig, SiglipModel

from audio_vla_core.model.config import TowerConfig, preset
from audio_vla_core.model.errors import ObservationError
from audio_vla_core.model.vision import VisionEncoder, build_tower, image_to_pixels

TINY = preset("tiny").vision
VIT = dict(hidden_size=32, num_hidden_layers=3, num_attention_heads=2, patch_size=14,
           image_size=112)


def test_encoder_concatenates_patch_tokens_of_both_towers() -> None:
    torch.manual_seed(0)
    encoder = VisionEncoder(TINY).eval()
    pixels = torch.rand(2, 2, 3, 112, 112)
    with torch.no_grad():
        features = encoder(pixels)
        images = pixels.flatten(0, 1)
        dino, siglip = encoder.towers
        mean, std = encoder.mean, encoder.std
        dino_out = dino(pixel_values=(images - mean[0]) / std[0], output_hidden_states=True)
        siglip_out = siglip(pixel_values=(images - mean[1]) / std[1], output_hidden_states=True)
    assert features.shape == (2, 2 * 64, 32 + 32)
    assert dino_out.hidden_states[-1].shape[1] == 65  # class token first, dropped
    per_image = features.reshape(4, 64, 64)
    torch.testing.assert_close(per_image[..., :32], dino_out.hidden_states[-1][:, 1:])
    torch.testing.assert_close(per_image[..., 32:], siglip_out.hidden_states[-1])


def test_feature_layer_drops_the_blocks_after_it() -> None:
    torch.manual_seed(0)
    full = build_tower(TowerConfig("dinov2", VIT, feature_layer=-1)).eval()
    cut = build_tower(TowerConfig("dinov2", VIT, feature_layer=-2)).eval()
    assert (len(full.encoder.layer), len(cut.encoder.layer)) == (3, 2)
    cut.load_state_dict(full.state_dict(), strict=False)
    x = torch.rand(1, 3, 112, 112)
    with torch.no_grad():
        expected = full(pixel_values=x, output_hidden_states=True).hidden_states[-2]
        got = cut(pixel_values=x, output_hidden_states=True).hidden_states[-1]
    torch.testing.assert_close(got, expected)


def test_towers_load_from_local_directories(tmp_path: Path) -> None:
    torch.manual_seed(1)
    dino = Dinov2Model(Dinov2Config(**VIT, mlp_ratio=2))
    dino.save_pretrained(tmp_path / "dinov2")
    # SigLIP so400m is published as a full SiglipModel (text + vision): load its vision part.
    siglip = SiglipModel(SiglipConfig(
        vision_config=dict(VIT, intermediate_size=64),
        text_config=dict(hidden_size=32, num_hidden_layers=1, num_attention_heads=2,
                         intermediate_size=64, vocab_size=100)))
    siglip.save_pretrained(tmp_path / "siglip")
    loaded_dino = build_tower(TowerConfig("dinov2", pretrained=str(tmp_path / "dinov2")))
    loaded_siglip = build_tower(TowerConfig("siglip", pretrained=str(tmp_path / "siglip")))
    torch.testing.assert_close(loaded_dino.embeddings.patch_embeddings.projection.weight,
                               dino.embeddings.patch_embeddings.projection.weight)
    torch.testing.assert_close(loaded_siglip.encoder.layers[1].mlp.fc1.weight,
                               siglip.vision_model.encoder.layers[1].mlp.fc1.weight)
    assert len(loaded_siglip.encoder.layers) == 2 and not hasattr(loaded_siglip, "head")


def test_image_to_pixels_resizes_and_scales() -> None:
    image = np.full((480, 640, 3), 255, dtype=np.uint8)
    image[..., 1] = 0
    pixels = image_to_pixels(image, 112, torch.device("cpu"))
    assert pixels.shape == (3, 112, 112)
    torch.testing.assert_close(pixels[0], torch.ones(112, 112))
    torch.testing.assert_close(pixels[1], torch.zeros(112, 112))


@pytest.mark.parametrize("image", [np.zeros((48, 64, 3), np.float32),
                                   np.zeros((48, 64), np.uint8), np.zeros((48, 64, 4), np.uint8)])
def test_image_to_pixels_rejects_non_rgb8(image: np.ndarray) -> None:
    with pytest.raises(ObservationError, match="uint8 H x W x 3"):
        image_to_pixels(image, 112, torch.device("cpu"))


def test_patch_size_mismatch_is_a_config_error() -> None:
    from audio_vla_core.errors import ConfigError

    bad = dataclasses.replace(TINY, towers=TINY.towers[:1], patch_size=16, image_size=128)
    with pytest.raises(ConfigError, match="patch size 14"):
        VisionEncoder(bad)
