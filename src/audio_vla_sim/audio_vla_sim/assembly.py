"""Builds the running simulation from the node's config: world, outputs, emulated arm on its
SLCAN link, leader, renderer; one ``close()`` (safe to repeat) takes it all down."""

from __future__ import annotations

from dataclasses import dataclass

from audio_vla_sim.config import SimNodeConfig
from audio_vla_sim.contact_audio import AudioConfig
from audio_vla_sim.erasing import EraseConfig
from audio_vla_sim.expert import expert_for
from audio_vla_sim.pipeline import AudioSink, SimOutputs
from audio_vla_sim.plant import WorkcellPiper
from audio_vla_sim.rendering import CameraRenderer
from audio_vla_sim.sound_library import SoundLibrary, shipped_library_path
from audio_vla_sim.world import HOME, Workcell, WorldConfig
from piper_driver.sim.device import SimConfig
from piper_driver.sim.leader import LeaderConfig, ScriptedLeader
from piper_driver.sim.model import ModelConfig
from piper_driver.sim.runner import SimRunner
from piper_driver.sim.slcan import SlcanServer


@dataclass
class Simulation:
    world: Workcell
    outputs: SimOutputs
    device: WorkcellPiper
    runner: SimRunner
    renderer: CameraRenderer

    def start(self) -> None:
        self.runner.start()

    def close(self) -> None:
        self.runner.close()  # joins the physics thread and closes the SLCAN link
        self.renderer.close()


def build_simulation(c: SimNodeConfig, *, erase: EraseConfig, audio: AudioConfig,
                     audio_sink: AudioSink | None) -> Simulation:
    world = Workcell(WorldConfig(task=c.task, camera_size=(c.camera_height, c.camera_width),
                                 erase=erase, mark_seed=c.mark_seed))
    library = SoundLibrary.load(c.sound_library or shipped_library_path(), audio.sample_rate)
    outputs = SimOutputs(world, library, audio=audio, audio_sink=audio_sink)
    leader: ScriptedLeader | None = None
    if c.leader == "expert":
        leader = expert_for(c.task, world.model, world.config.layout, c.expert_speed)
    elif c.leader == "sine":
        leader = ScriptedLeader(LeaderConfig(c.leader_period_s))
    follower = leader is not None
    device = WorkcellPiper(
        SimConfig(feedback_hz=c.feedback_hz,
                  model=ModelConfig(initial=HOME, enabled=c.enabled or follower,
                                    follower=follower)),
        world, on_tick=outputs.tick)
    renderer = CameraRenderer(world, ("third_person", "wrist"), c.camera_height, c.camera_width)
    link = SlcanServer(c.slcan)
    runner = SimRunner(device, link, leader=leader, realtime_priority=c.realtime_priority)
    return Simulation(world, outputs, device, runner, renderer)
