"""Forward latency of the Audio-VLA model (random weights), p50/p99, against a baseline.

The baseline, measured in the same run, is the Llama backbone alone on the same sequence
length, so the ratio shows what the encoders and heads add. On the CPU the end-to-end
``Policy.predict`` (two 480x640 images resized, instruction tokenized) is timed as well.

    python bench/model/bench_forward.py                                # tiny, CPU
    python bench/model/bench_forward.py --preset paper --device cuda   # bf16 on a GPU
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable

import numpy as np
import torch
from tokenizers import Tokenizer, models, pre_tokenizers
from transformers import PreTrainedTokenizerFast

from audio_vla_core.model.backbone import run_llm
from audio_vla_core.model.config import preset
from audio_vla_core.model.flops import dummy_inputs, summarize
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.normalization import NormStats
from audio_vla_core.model.observation import Observation
from audio_vla_core.model.policy import Policy, bf16_supported, prepare_for_inference
from audio_vla_core.model.tokenizer import load_tokenizer

TARGET_MS = 100.0
LOW = np.array([-2.618, 0.0, -2.967, -1.745, -1.22, -2.094, 0.0], dtype=np.float32)
HIGH = np.array([2.618, 3.14, 0.0, 1.745, 1.22, 2.094, 0.07], dtype=np.float32)


def timed(fn: Callable[[], object], device: torch.device, warmup: int,
          iters: int) -> tuple[float, float]:
    """p50 and p99 wall time of ``fn`` in ms (device work included)."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(iters):
        if device.type == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        fn()
        if device.type == "cuda":
            torch.cuda.synchronize()
        samples.append((time.perf_counter() - start) * 1e3)
    return statistics.median(samples), float(np.percentile(samples, 99))


def word_tokenizer(directory: str):
    """A stand-in tokenizer (every word -> <unk>): latency does not depend on the vocabulary."""
    tok = Tokenizer(models.WordLevel({"<unk>": 0, "<s>": 1}, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="<unk>").save_pretrained(directory)
    return load_tokenizer(directory)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--batch", type=int, default=1)
    parser.add_argument("--language-tokens", type=int, default=32)
    parser.add_argument("--iters", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    parser.add_argument("--bf16", action=argparse.BooleanOptionalAction, default=None,
                        help="default: on where the device supports it (CUDA)")
    args = parser.parse_args()

    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    bf16 = bf16_supported(device) if args.bf16 is None else args.bf16
    config = preset(args.preset)
    torch.manual_seed(0)
    with torch.device(device):
        model = AudioVlaModel(config)
    model.normalizer.set_stats(NormStats(LOW, HIGH, LOW, HIGH))
    model = prepare_for_inference(model, device, bf16)
    inputs = dummy_inputs(config, args.batch, args.language_tokens, device)
    inputs.pixels.uniform_()
    if inputs.audio is not None:
        inputs.audio.uniform_(-0.5, 0.5)
    autocast = torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16)
    with torch.inference_mode(), autocast:
        embeds, _ = model.embed(inputs)

    def backbone() -> None:
        with torch.inference_mode(), autocast:
            run_llm(model.llm, embeds, None)

    def forward() -> None:
        with torch.inference_mode(), autocast:
            model(inputs)

    if device.type == "cuda":
        torch.cuda.empty_cache()
        torch.cuda.reset_peak_memory_stats()
    rows = [("llama backbone (baseline)", *timed(backbone, device, args.warmup, args.iters)),
            ("model forward", *timed(forward, device, args.warmup, args.iters))]
    if device.type == "cpu" and args.batch == 1:
        with tempfile.TemporaryDirectory() as tmp:
            policy = Policy(model, word_tokenizer(tmp), device, bf16=bf16)
        rng = np.random.default_rng(0)
        observation = Observation(
            images={c: rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
                    for c in config.vision.cameras},
            audio=rng.uniform(-0.5, 0.5, (config.audio.channels, config.audio.samples)
                              ).astype(np.float32),
            proprio=(LOW + HIGH) / 2, instruction="pick up the cup")
        rows.append(("Policy.predict (480x640)",
                     *timed(lambda: policy.predict(observation), device, args.warmup, args.iters)))

    flops = summarize(config, language_tokens=args.language_tokens, batch_size=args.batch).flops
    print(f"preset {config.name}, device {device} "
          f"({torch.cuda.get_device_name(device) if device.type == 'cuda' else 'cpu'}), "
          f"batch {args.batch}, bf16 {bf16}, {torch.get_num_threads()} threads, "
          f"sequence {embeds.shape[1]} tokens, {flops / 1e9:,.2f} GFLOP/forward")
    base = rows[0][1]
    print(f"{'':<28}{'p50 ms':>10}{'p99 ms':>10}{'x baseline':>12}{'x target':>10}")
    for name, p50, p99 in rows:
        print(f"{name:<28}{p50:>10.2f}{p99:>10.2f}{p50 / base:>12.2f}{p50 / TARGET_MS:>10.2f}")
    print(f"forward throughput: {flops / (rows[1][1] / 1e3) / 1e12:.2f} TFLOP/s")
    if device.type == "cuda":
        print(f"peak GPU memory: {torch.cuda.max_memory_allocated(device) / 2**30:.2f} GiB")


if __name__ == "__main__":
    main()
