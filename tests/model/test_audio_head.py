"""The ESResNeXt-FBSP head and ``load_audioclip_head`` against an AudioCLIP-layout checkpoint
built from the architecture's facts, and against an independent functional reference."""
from __future__ import annotations

import datetime
from pathlib import Path

import audioclip_reference as ref
import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from audio_vla_core.model.audio import ESResNeXtFBSP, load_audioclip_head, load_head_weights
from audio_vla_core.model.config import preset
from audio_vla_core.model.errors import CheckpointError
from audio_vla_core.model.fbsp import blackman_harris

CLIP_KEYS = ("visual.conv1.weight", "transformer.resblocks.0.attn.in_proj_weight",
             "logit_scale_ai")


@pytest.fixture(scope="module")
def audio_state() -> dict[str, torch.Tensor]:
    return ref.audioclip_audio_state(seed=1)


@pytest.fixture(scope="module")
def full_checkpoint(tmp_path_factory: pytest.TempPathFactory,
                    audio_state: dict[str, torch.Tensor]) -> Path:
    """AudioCLIP's full-model layout: audio keys under ``audio.``, image/text keys beside them."""
    state = {f"audio.{k}": v for k, v in audio_state.items()}
    state.update({k: torch.zeros(2) for k in CLIP_KEYS})
    path = tmp_path_factory.mktemp("audioclip") / "AudioCLIP-Full-Training.pt"
    torch.save(state, path)
    return path


@pytest.fixture(scope="module")
def loaded(full_checkpoint: Path) -> ESResNeXtFBSP:
    return load_audioclip_head(full_checkpoint, hop_length=256, win_length=1024)


@pytest.fixture(scope="module")
def wave() -> torch.Tensor:
    return torch.from_numpy(np.random.default_rng(3).uniform(-0.3, 0.3, (2, 1764))).float()


def test_full_checkpoint_loads_every_key(loaded: ESResNeXtFBSP,
                                         audio_state: dict[str, torch.Tensor]) -> None:
    own = loaded.state_dict()
    expected = {k for k in audio_state if k not in ("window", "fbsp.bias")}
    assert set(own) == expected
    assert all(torch.equal(own[k], audio_state[k]) for k in expected)
    assert not loaded.training


def test_window_comes_from_win_length_not_the_checkpoint(loaded: ESResNeXtFBSP) -> None:
    assert torch.equal(loaded.window, blackman_harris(1024))


def test_front_end_equals_reference(loaded: ESResNeXtFBSP, audio_state: dict[str, torch.Tensor],
                                    wave: torch.Tensor) -> None:
    with torch.no_grad():
        bands = loaded.log_power_bands(wave)
        exact = _copy(loaded).double().log_power_bands(wave.double())
    assert bands.shape == (2, 3, 341, 4)  # 1764 samples, hop 256, win 1024 -> 4 frames
    for row in range(2):
        expected = ref.log_power_bands(wave[row].double().numpy(), audio_state, hop=256, win=1024)
        np.testing.assert_allclose(exact[row].numpy(), expected, atol=1e-6)
        np.testing.assert_allclose(bands[row].numpy(), expected, atol=0.05)  # float32


def test_bands_are_bins_0_to_1022_in_three_blocks_of_341(loaded: ESResNeXtFBSP,
                                                         wave: torch.Tensor) -> None:
    head = _copy(loaded)
    with torch.no_grad():
        base = head.log_power_bands(wave)
        head.fbsp.fb[[1023, 1024]] *= 4.0  # the two top bins are not part of any band
        assert torch.equal(head.log_power_bands(wave), base)
        head.fbsp.fb[341] *= 4.0  # bin 341 is the first row of the second band
        changed = (head.log_power_bands(wave) != base).any(dim=-1)
    assert changed.nonzero().tolist() == [[0, 1, 0], [1, 1, 0]]


def test_silence_hits_the_log_floor(loaded: ESResNeXtFBSP) -> None:
    # -1/65536 stands for int16 -0.5, which AudioCLIP's rescaling maps to exactly 0.
    silent = torch.full((1, 1764), -1 / 65536)
    with torch.no_grad():
        bands = loaded.log_power_bands(silent)
    assert torch.all(bands == 10 * np.log10(np.float32(1e-18)))


def test_head_equals_reference(loaded: ESResNeXtFBSP, audio_state: dict[str, torch.Tensor],
                               wave: torch.Tensor) -> None:
    with torch.no_grad():
        out = loaded(wave)
        expected = ref.trunk(loaded.log_power_bands(wave), audio_state)
    assert out.shape == (2, 1024) and torch.isfinite(out).all()
    torch.testing.assert_close(out, expected, rtol=1e-4, atol=1e-4)


def test_output_depends_on_the_loaded_batchnorm_statistics(
        loaded: ESResNeXtFBSP, wave: torch.Tensor) -> None:
    forgotten = _copy(loaded)
    for module in forgotten.modules():
        if isinstance(module, torch.nn.BatchNorm2d):
            module.reset_running_stats()
    with torch.no_grad():
        assert not torch.allclose(forgotten(wave), loaded(wave), rtol=1e-2, atol=1e-2)


def test_audio_only_safetensors_file_gives_the_same_head(
        tmp_path: Path, audio_state: dict[str, torch.Tensor], loaded: ESResNeXtFBSP,
        wave: torch.Tensor) -> None:
    path = tmp_path / "ESRNXFBSP.safetensors"
    save_file({k: v.contiguous() for k, v in audio_state.items()}, path)
    head = load_audioclip_head(path, hop_length=256, win_length=1024)
    with torch.no_grad():
        torch.testing.assert_close(head(wave), loaded(wave), rtol=0, atol=0)


def test_audioclip_defaults_frame_one_second_into_77_frames(full_checkpoint: Path) -> None:
    head = load_audioclip_head(full_checkpoint)  # AudioCLIP's own hop 561, window 1654
    assert torch.equal(head.window, blackman_harris(1654))
    with torch.no_grad():
        assert head.log_power_bands(torch.zeros(1, 44100)).shape == (1, 3, 341, 77)


def _copy(head: ESResNeXtFBSP) -> ESResNeXtFBSP:
    clone = ESResNeXtFBSP(head.config)
    clone.load_state_dict(head.state_dict())
    return clone.eval()


# Key checking on the tiny head: the same loader, small files.
TINY = preset("tiny").audio.head


def _tiny_file(tmp_path: Path, edit) -> Path:
    state = dict(ESResNeXtFBSP(TINY).state_dict())
    state["window"] = torch.ones(1654)
    state["fbsp.bias"] = torch.empty(0)
    edit(state)
    path = tmp_path / "audio.safetensors"
    save_file({k: v.contiguous() for k, v in state.items()}, path)
    return path


@pytest.mark.parametrize(("edit", "message"), [
    (lambda s: s.pop("layer3.0.bn2.running_var"), r"1 missing \(layer3\.0\.bn2\.running_var\)"),
    (lambda s: s.update({"fbsp.extra": torch.zeros(1)}), r"1 unexpected \(fbsp\.extra\)"),
    (lambda s: s.update({"fc.weight": torch.zeros(527, 256)}),
     r"fc\.weight: file \[527, 256\] vs model \[64, 256\]"),
    (lambda s: s.update({"fbsp.bias": torch.zeros(1025, 2)}), r"fbsp\.bias has 2050 values"),
])
def test_bad_keys_are_named(tmp_path: Path, edit, message: str) -> None:
    with pytest.raises(CheckpointError, match=message):
        load_head_weights(ESResNeXtFBSP(TINY), _tiny_file(tmp_path, edit))


def test_pickle_with_code_is_refused_by_weights_only(tmp_path: Path) -> None:
    path = tmp_path / "evil.pt"
    torch.save({"fc.weight": datetime.date(2020, 1, 1)}, path)  # not a weights-only type
    with pytest.raises(CheckpointError, match="not a plain tensor dictionary"):
        load_head_weights(ESResNeXtFBSP(TINY), path)
