"""Workcell real-time budget: physics only (the baseline), contact audio, both cameras.

For each task the scripted expert drives the arm for SIM_S simulated seconds, three times:
physics only; physics + contact audio; physics + audio + both cameras at 30 fps of simulated
time (240x320, with JPEG encoding as sim_node does). Everything runs in this one thread, as
fast as it can, so the figures are process CPU seconds per simulated second (OSMesa's
llvmpipe may render on more than one thread; its CPU time is counted). sim_node runs physics + audio
on one thread and rendering on another, so on 2 cores its real-time factor is bounded by the
slower of the two: RTF(2 cores) = 1 / max(physics + audio, cameras), per simulated second.

Run: .venv/bin/python bench/sim/bench_sim.py [SIM_S]   (MUJOCO_GL defaults to osmesa/egl)
"""

from __future__ import annotations

import sys
import time

import cv2

import audio_vla_sim  # noqa: F401  (picks the GL backend before mujoco loads)
from audio_vla_sim.expert import expert_for
from audio_vla_sim.pipeline import SimOutputs
from audio_vla_sim.rendering import CameraRenderer
from audio_vla_sim.sound_library import SoundLibrary, shipped_library_path
from audio_vla_sim.world import Workcell, WorldConfig

TICK = 0.005  # the emulated arm's 200 Hz feedback tick = one physics advance
FPS = 30.0


def run(task: str, sim_s: float, library: SoundLibrary, *, audio: bool,
        cameras: bool) -> dict[str, float]:
    world = Workcell(WorldConfig(task, camera_size=(240, 320)))
    expert = expert_for(task, world.model, world.config.layout)
    outputs = SimOutputs(world, library) if audio else None
    renderer = CameraRenderer(world, ("third_person", "wrist"), 240, 320) if cameras else None
    audio_s = render_s = 0.0
    frames = 0
    next_frame = 0.0
    if outputs is not None:  # time the audio work inside the physics step
        sink = world.contact_sink

        def timed(t, samples, hand):
            nonlocal audio_s
            t0 = time.process_time()
            sink(t, samples, hand)
            audio_s += time.process_time() - t0

        world.contact_sink = timed
    cpu0, wall0 = time.process_time(), time.perf_counter()
    t = 0.0
    while t < sim_s:
        world.follow(expert.position(t), TICK)
        t += TICK
        if outputs is not None:
            a0 = time.process_time()
            outputs.tick()
            audio_s += time.process_time() - a0
        if renderer is not None and world.time >= next_frame:
            r0 = time.process_time()
            _, images = renderer.render()
            for rgb in images.values():
                cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                             [cv2.IMWRITE_JPEG_QUALITY, 90])
            render_s += time.process_time() - r0
            frames += 1
            next_frame += 1.0 / FPS
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    if renderer is not None:
        renderer.close()
    return {"sim": world.time, "cpu": cpu, "wall": wall, "audio": audio_s, "render": render_s,
            "frames": frames, "steps": world.steps,
            "events": outputs.audio.events if outputs else 0}


def main() -> None:
    sim_s = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    library = SoundLibrary.load(shipped_library_path(), 44100)
    print(f"workcell bench: {sim_s:g} s simulated per run, cameras 2 x 240x320 at {FPS:g} fps, "
          f"process CPU s per simulated s")
    print(f"{'task':5} {'physics':>8} {'+audio':>8} {'+cameras':>9} {'audio/step':>11} "
          f"{'audio/25Hz':>11} {'ms/frame':>9} {'RTF 1 core':>11} {'RTF 2 cores':>12} "
          f"{'of phys RTF':>12}")
    for task in ("EAWM", "S5GO"):
        base = run(task, sim_s, library, audio=False, cameras=False)
        audio = run(task, sim_s, library, audio=True, cameras=False)
        full = run(task, sim_s, library, audio=True, cameras=True)
        physics = base["cpu"] / base["sim"]
        with_audio = audio["cpu"] / audio["sim"]
        with_cams = full["cpu"] / full["sim"]
        per_step_us = audio["audio"] / audio["steps"] * 1e6
        per_chunk_ms = audio["audio"] / (audio["sim"] * 25) * 1e3
        frame_ms = full["render"] / max(full["frames"], 1) * 1e3
        cams = full["render"] / full["sim"]
        rtf1 = 1.0 / with_cams
        rtf2 = 1.0 / max(with_cams - cams, cams)
        print(f"{task:5} {physics:8.3f} {with_audio:8.3f} {with_cams:9.3f} "
              f"{per_step_us:9.1f}us {per_chunk_ms:9.2f}ms {frame_ms:9.1f} {rtf1:11.2f} "
              f"{rtf2:12.2f} {rtf2 * physics:11.2f}x")
        print(f"      ({audio['events']} sound events, {full['frames']} frame pairs, "
              f"physics-only RTF {1 / physics:.1f}, wall {base['wall']:.1f}/{audio['wall']:.1f}/"
              f"{full['wall']:.1f} s)")


if __name__ == "__main__":
    main()
