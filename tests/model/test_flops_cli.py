"""``audio-vla model info``: counts on the meta device, exact for the paper preset."""
from __future__ import annotations

import subprocess
import sys

import pytest

from audio_vla_core.model.config import preset
from audio_vla_core.model.flops import summarize

# Llama-2-7B without lm_head: embeddings + 32 x (attention 4 x 4096^2 + MLP 3 x 4096 x 11008
# + 2 norms) + final norm; LoRA r=32 on its 7 linear layers per block.
LLAMA2_7B = 32000 * 4096 + 32 * (4 * 4096**2 + 3 * 4096 * 11008 + 2 * 4096) + 4096
LLAMA2_7B_LORA = 32 * 32 * (4 * (4096 + 4096) + 3 * (4096 + 11008))


@pytest.fixture(scope="module")
def paper():
    return summarize(preset("paper"), language_tokens=32)


def test_paper_counts_match_llama2_7b(paper) -> None:
    llm = next(c for c in paper.components if c.name == "llm")
    assert (llm.params, llm.trainable) == (LLAMA2_7B + LLAMA2_7B_LORA, LLAMA2_7B_LORA)
    assert paper.sequence_length == 32 + 512 + 2 + 1 + 175
    # Dense matmuls dominate: about 2 FLOPs per weight per token, plus attention.
    dense = 2 * (LLAMA2_7B - 32000 * 4096) * paper.sequence_length
    assert dense < llm.flops < 1.1 * dense
    assert 7.5e9 < paper.params < 7.8e9 and paper.flops == sum(c.flops for c in paper.components)


def test_ablations_change_the_counts(paper) -> None:
    vision_only = summarize(preset("paper", vision_only=True), language_tokens=32)
    frozen = summarize(preset("paper", audio_lora=False), language_tokens=32)
    names = {c.name for c in vision_only.components}
    assert "audio" not in names and "audio_projector" not in names
    assert vision_only.sequence_length == paper.sequence_length - 2
    audio = next(c for c in frozen.components if c.name == "audio")
    assert audio.trainable == 0 and audio.params < next(
        c.params for c in paper.components if c.name == "audio")


SCRIPT = """
import argparse, resource, sys
import audio_vla_core.cli.model as cli
print("torch imported at start:", "torch" in sys.modules)
parser = argparse.ArgumentParser(prog="audio-vla")
cli.add_parser(parser.add_subparsers())
args = parser.parse_args(sys.argv[1:])
code = args.func(args)
print("peak MB:", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)
sys.exit(code)
"""


def test_cli_info_paper_allocates_no_weights() -> None:
    done = subprocess.run([sys.executable, "-c", SCRIPT, "model", "info", "--preset", "paper"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "torch imported at start: False" in out
    assert "total                     7.64 B       312 M        10.5 T" in out
    assert "= 722 tokens" in out and "FLOPs per forward: 10.5 TFLOP" in out
    peak_mb = int(out.rsplit("peak MB:", 1)[1])
    assert peak_mb < 3000, "7.6 B float32 weights alone would take 30 GB"
