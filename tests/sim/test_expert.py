"""The scripted experts, as `workcell-teleop` runs them: leader frames to piper-sim's follower
arm (its mode rules and tracking limits) with MuJoCo as the plant, in simulated time."""

from __future__ import annotations

from audio_vla_sim.expert import expert_for
from audio_vla_sim.pipeline import SimOutputs
from audio_vla_sim.plant import WorkcellPiper
from audio_vla_sim.world import HOME, Workcell, WorldConfig
from piper_driver.sim.device import SimConfig
from piper_driver.sim.model import ModelConfig

TICK = 0.005


def run_expert(task: str, library, cycles: float):
    world = Workcell(WorldConfig(task))
    outputs = SimOutputs(world, library)
    arm = WorkcellPiper(SimConfig(model=ModelConfig(initial=HOME, enabled=True, follower=True)),
                        world, on_tick=outputs.tick)
    expert = expert_for(task, world.model, world.config.layout)
    readings = []
    for k in range(round(cycles * expert.config.period_s / TICK)):
        arm.apply_leader(expert.frames(k * TICK))
        arm.tick(k * TICK)
        if world.has_scale and k % 20 == 0:
            readings.append(outputs.scale_reading())
    return world, readings


def test_the_eawm_expert_erases_most_of_the_marks(library):
    world, _ = run_expert("EAWM", library, cycles=0.0)
    before = world.board.mark_area_m2()
    world, _ = run_expert("EAWM", library, cycles=1.0)
    assert world.board.mark_area_m2() < 0.5 * before


def test_the_s5go_expert_takes_oats_out_of_the_bowl(library):
    world, readings = run_expert("S5GO", library, cycles=2.0)
    settled = [r.grams for r in readings if r is not None and r.stable]
    layout = world.config.layout
    # 5 g (5 oats) left the bowl in two cycles here; the scale reads it once it settles.
    assert settled[0] - settled[-1] >= 3.0, settled
    assert world.particles_in(layout.bowl_center, layout.bowl_radius) <= layout.particles - 3
