"""Policy pipeline: per-tick overhead around the model, and the executed action rate closed loop.

1. Overhead (in process, the shipped checkpoint): at each 25 Hz tick the policy node assembles
   an observation from live-rate streams (two 640x480 cameras at 30 fps, 25 Hz audio chunks,
   200 Hz joint states), pre-processes it (the model's resize, tokenise, tensors), runs the
   forward pass and turns the chunk into a JointTrajectory. Everything but the forward is
   overhead; the forward, timed in the same loop, is the reference it is compared with.
   Target: p99 < 5 ms. Frames are area-resized to 224 as they arrive, as the node does, and
   that cost is printed separately.
2. Executed action rate (the `sim` profile through the launcher: piper-sim on an SLCAN pty, the
   driver executing chunks, synthetic sensors, the policy replanning every tick): the arm's
   joint commands (0x155 frames in piper-sim's trace) per second, once with the shipped model
   (baseline, its forward as fast as this machine runs it) and once with a stand-in model whose
   forward takes exactly 80 % of the 40 ms period (paced_policy_node.py).
   Target: 25.0 +- 0.1 Hz while inference runs.

    .venv/bin/python bench/policy/bench_policy.py [--ticks 500] [--duration 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CHECKPOINT = REPO / "checkpoints" / "sim-tiny"
PERIOD_S = 0.04
NS = 1_000_000_000


def percentiles(values_s: list[float]) -> str:
    ms = np.array(values_s) * 1e3
    return f"p50 {np.percentile(ms, 50):6.2f} ms  p99 {np.percentile(ms, 99):6.2f} ms"


def overhead(ticks: int) -> None:
    import torch

    from audio_vla_core.model.observation import collate
    from audio_vla_core.model.policy import Policy
    from audio_vla_core.policy.assembly import ObservationAssembler
    from audio_vla_core.policy.config import JOINT_NAMES
    from audio_vla_core.policy.model_input import (
        arrived_image,
        model_observation,
        training_image_size,
    )
    from audio_vla_core.ros.conversions import chunk_to_msg

    torch.set_num_threads(1)  # as the node runs it (cpu_threads: 1)
    policy = Policy.from_checkpoint(CHECKPOINT)
    m = policy.config
    assembler = ObservationAssembler(tuple(m.vision.cameras), m.audio.sample_rate,
                                     m.audio.channels, m.audio.samples)
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (480, 640, 3), np.uint8) for _ in range(4)]
    block = m.audio.sample_rate // 25
    t = 10 * NS
    next_image = next_audio = next_joint = t - NS
    first_frame = 0
    size = training_image_size(m)
    phases = {"assemble": [], "pre-process": [], "forward": [], "post-process": []}
    arrivals = []
    for tick in range(ticks + 20):  # the first 20 warm up
        t += NS // 25
        while next_image <= t:  # the streams up to this tick, at their own rates
            for c in m.vision.cameras:
                a0 = time.perf_counter()
                image = arrived_image(frames[(next_image // 33_333_333) % 4], size)
                arrivals.append(time.perf_counter() - a0)
                assembler.add_image(c, next_image, image)
            next_image += 33_333_333
        while next_audio + block * NS // m.audio.sample_rate <= t:
            assembler.add_audio(first_frame, next_audio,
                                rng.standard_normal((block, m.audio.channels), np.float32))
            first_frame += block
            next_audio += block * NS // m.audio.sample_rate
        while next_joint <= t:
            assembler.add_joints(next_joint, rng.standard_normal(7).astype(np.float32))
            next_joint += 5_000_000
        t0 = time.perf_counter()
        obs = assembler.assemble(t)
        t1 = time.perf_counter()
        observation = model_observation(obs, "follow the demonstration trajectory", size)
        inputs = collate([observation], m, policy.tokenizer, policy.device)
        t2 = time.perf_counter()
        with torch.inference_mode():
            actions = policy.model(inputs)
        t3 = time.perf_counter()
        chunk = policy.model.normalizer.unnormalize_actions(actions.float()).cpu().numpy()[0]
        chunk_to_msg(chunk, obs.stamp_ns, JOINT_NAMES, PERIOD_S)
        t4 = time.perf_counter()
        if tick >= 20:
            for name, dt in zip(phases, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
                phases[name].append(dt)
    total = [a + b + c for a, b, c in zip(phases["assemble"], phases["pre-process"],
                                          phases["post-process"], strict=True)]
    print(f"== per-tick pipeline, {ticks} ticks, one torch thread")
    for name, values in phases.items():
        print(f"  {name:13s} {percentiles(values)}")
    print(f"  {'overhead':13s} {percentiles(total)}   (all but the forward; target p99 < 5 ms)")
    print(f"  off the tick: resizing a 640x480 frame on arrival {percentiles(arrivals)}, "
          f"{len(arrivals) / ticks * 25:.0f} frames/s")


def trace_rate(trace: Path, skip_s: float) -> tuple[float, float, float, int]:
    """Joint-command frames (0x155) per second after ``skip_s``: mean, worst and best 1 s."""
    times = np.array([float(line.split(",", 1)[0]) for line in trace.read_text().splitlines()
                      if line.split(",")[1] == "155"])
    times = times[times >= times[0] + skip_s]
    mean = (len(times) - 1) / (times[-1] - times[0])
    edges = np.arange(times[0], times[-1] - 1.0, 1.0)
    per_second = [np.count_nonzero((times >= e) & (times < e + 1.0)) for e in edges]
    return mean, min(per_second), max(per_second), len(times)


def closed_loop(forward_s: float, duration: float, out: Path) -> dict:
    from audio_vla_core.launch.profile import load_profile
    from audio_vla_core.launch.supervisor import Supervisor

    trace = out / f"trace-{forward_s:.3f}.csv"
    summary = out / f"summary-{forward_s:.3f}.json"
    profile = load_profile("sim", overrides=["policy.replan_every=1",
                                             f"run_summary.summary_path={summary}"])
    nodes = []
    for spec in profile.nodes:
        if spec.name == "piper_sim":
            spec = dataclasses.replace(spec, args=(*spec.args, "--trace", str(trace)))
        if spec.name == "policy" and forward_s:
            spec = dataclasses.replace(
                spec, executable=sys.executable,
                args=(str(Path(__file__).with_name("paced_policy_node.py")),),
                environment={**spec.environment, "BENCH_FORWARD_S": str(forward_s)})
        nodes.append(spec)
    log = io.StringIO()
    Supervisor(dataclasses.replace(profile, nodes=tuple(nodes)), out=log).run(
        duration, handle_signals=False)
    (out / f"log-{forward_s:.3f}.txt").write_text(log.getvalue())
    mean, worst, best, count = trace_rate(trace, skip_s=8.0)  # past start-up and warm-up
    return {"rate": mean, "worst": worst, "best": best, "count": count,
            **json.loads(summary.read_text())}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ticks", type=int, default=500)
    p.add_argument("--duration", type=float, default=25.0, help="s per closed-loop run")
    p.add_argument("--skip-closed-loop", action="store_true")
    args = p.parse_args()
    overhead(args.ticks)
    if args.skip_closed_loop:
        return
    with tempfile.TemporaryDirectory(prefix="bench-policy-") as tmp:
        print(f"== closed loop, sim profile, replan every tick, {args.duration:g} s per run")
        for label, forward_s in (("shipped model (baseline)", 0.0),
                                 ("32 ms stand-in forward", 0.8 * PERIOD_S)):
            r = closed_loop(forward_s, args.duration, Path(tmp))
            print(f"  {label:24s} executed {r['rate']:6.2f} Hz (1 s windows {r['worst']}-"
                  f"{r['best']}), {r['chunks']} chunks, inference p50 "
                  f"{r['inference_p50_ms']} / p99 {r['inference_p99_ms']} ms, obs->chunk p99 "
                  f"{r['observation_to_chunk_p99_ms']:.1f} ms, hold ticks {r['hold_ticks']}, "
                  f"refused {r['refusals']:.0f}")


if __name__ == "__main__":
    main()
