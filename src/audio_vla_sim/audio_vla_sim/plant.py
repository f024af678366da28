"""piper-sim's emulated arm with MuJoCo as its plant.

``SimulatedPiper`` keeps everything the bus sees (modes, enable, limits, e-stop, leader
following, feedback frames); here its joint tracking becomes the *reference* that the MuJoCo
position servos follow, and the positions and velocities it reports are MuJoCo's measured ones,
so an arm blocked by the table reports where it really is.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from piper_driver.limits import DOF
from piper_driver.sim.device import SimConfig, SimulatedPiper
from piper_driver.sim.model import ArmModel, ModelConfig, track_target


class Plant:
    """What the arm model needs from the physics: follow a reference, report the joints."""

    def follow(self, reference: Sequence[float], dt: float) -> None: ...

    def measured(self) -> tuple[list[float], list[float]]: ...


class PlantArmModel(ArmModel):
    def __init__(self, config: ModelConfig, plant: Plant) -> None:
        super().__init__(config)
        self.plant = plant
        self.reference = list(config.initial)
        self.reference_velocities = [0.0] * DOF

    def advance(self, dt: float) -> None:
        """Reference toward the targets (as the unplugged simulator would move), then physics."""
        if not self.estopped:
            scale = self.speed_percent / 100.0
            c = self.config
            for j in range(DOF):
                if not self.enabled[j]:
                    self.reference_velocities[j] = 0.0
                    continue
                self.reference[j], self.reference_velocities[j] = track_target(
                    self.reference[j], self.reference_velocities[j], self.targets[j],
                    c.max_velocity[j] * scale, c.max_acceleration[j], dt)
        self.plant.follow(self.reference, dt)
        self.positions, self.velocities = self.plant.measured()


class WorkcellPiper(SimulatedPiper):
    """The simulated Piper whose joints are MuJoCo's; ``on_tick`` runs after every physics
    advance (audio, scale), still under the runner's lock."""

    def __init__(self, config: SimConfig, plant: Plant,
                 on_tick: Callable[[], None] | None = None) -> None:
        super().__init__(config)
        self.model = PlantArmModel(config.model, plant)
        self._on_tick = on_tick

    def tick(self, now: float):
        frames = super().tick(now)
        if self._on_tick is not None:
            self._on_tick()
        return frames
