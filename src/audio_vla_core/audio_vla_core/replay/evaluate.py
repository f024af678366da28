"""Open-loop evaluation: the policy on a bag's recorded observations, against the leader.

Each 25 Hz step of the episode becomes the training sample the dataset would build (same
images, audio window and proprio; see docs/data.md), the policy predicts its chunk, and the
chunk is compared with the leader positions recorded at t..t+K-1 where the episode still runs.
Steps are batched and nothing depends on wall time, so a run is as fast as the model allows
and two runs on one machine give identical numbers.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from audio_vla_core.data.dataset import EpisodeDataset
from audio_vla_core.data.index import build_index
from audio_vla_core.data.spec import NS, DatasetSpec
from audio_vla_core.policy.config import JOINT_NAMES


@dataclass(frozen=True)
class Evaluation:
    bag: Path
    times_s: np.ndarray  # [N] step times from the episode's first step
    predicted: np.ndarray  # [N, K, D] predicted chunks (robot units)
    recorded: np.ndarray  # [N, K, D] leader positions at the same times
    mask: np.ndarray  # [N, K] False past the episode's end
    proprio: np.ndarray  # [N, D] the follower's position at each step
    step_s: float
    wall_s: float

    @property
    def joint_names(self) -> tuple[str, ...]:
        return JOINT_NAMES[: self.predicted.shape[-1]]

    def per_joint_l1(self) -> np.ndarray:
        """[D] mean |predicted - recorded| over every valid chunk row."""
        error = np.abs(self.predicted - self.recorded)[self.mask]
        return error.mean(axis=0)

    def hold_l1(self) -> np.ndarray:
        """[D] the same for holding the current position: the do-nothing baseline."""
        hold = np.broadcast_to(self.proprio[:, None], self.recorded.shape)
        return np.abs(hold - self.recorded)[self.mask].mean(axis=0)

    def first_action_l1(self) -> np.ndarray:
        """[D] the same for the action each chunk starts with (what a replan_every=1 loop runs)."""
        return np.abs(self.predicted[:, 0] - self.recorded[:, 0]).mean(axis=0)

    @property
    def realtime_factor(self) -> float:
        """Episode time evaluated per wall-clock second."""
        return len(self) * self.step_s / self.wall_s if self.wall_s > 0 else float("inf")

    def __len__(self) -> int:
        return len(self.times_s)

    def as_dict(self) -> dict[str, object]:
        names = self.joint_names
        return {
            "bag": str(self.bag),
            "steps": len(self),
            "chunk_size": int(self.predicted.shape[1]),
            "l1_per_joint": dict(zip(names, map(float, self.per_joint_l1()), strict=True)),
            "l1_arm_mean_rad": float(self.per_joint_l1()[:6].mean()),
            "first_action_l1_per_joint": dict(
                zip(names, map(float, self.first_action_l1()), strict=True)
            ),
            "hold_l1_per_joint": dict(zip(names, map(float, self.hold_l1()), strict=True)),
        }


def evaluate(bag: Path, policy, *, batch_size: int = 8,
             progress: Callable[[int, int], None] | None = None) -> Evaluation:
    """``policy`` (an :class:`audio_vla_core.model.policy.Policy`) on every step of ``bag``."""
    spec = DatasetSpec.for_model(policy.config)
    data = EpisodeDataset([build_index(bag, spec)], spec)
    predicted, recorded, masks, times, proprio = [], [], [], [], []
    started = time.perf_counter()
    try:
        for begin in range(0, len(data), batch_size):
            samples = [data[i] for i in range(begin, min(begin + batch_size, len(data)))]
            predicted.append(policy.predict_batch([s.observation() for s in samples]))
            recorded += [s.actions for s in samples]
            masks += [s.action_mask for s in samples]
            times += [s.time_ns for s in samples]
            proprio += [s.proprio for s in samples]
            if progress:
                progress(begin + len(samples), len(data))
    finally:
        data.close()
    stamps = np.array(times, dtype=np.int64)
    return Evaluation(
        bag=bag,
        times_s=(stamps - stamps[0]) / NS,
        predicted=np.concatenate(predicted),
        recorded=np.stack(recorded),
        mask=np.stack(masks),
        proprio=np.stack(proprio),
        step_s=spec.step_ns / NS,
        wall_s=time.perf_counter() - started,
    )


def plot(evaluation: Evaluation, path: Path, horizon: int | None = None) -> None:
    """One panel per joint: the recorded leader, and the predicted action for each step (from
    the chunk predicted at that step, and from the chunk predicted ``horizon`` steps earlier)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = evaluation
    k = e.predicted.shape[1] - 1 if horizon is None else horizon
    names = e.joint_names
    figure, axes = plt.subplots(len(names), 1, figsize=(10, 1.6 * len(names)), sharex=True)
    for j, (ax, name) in enumerate(zip(axes, names, strict=True)):
        ax.plot(e.times_s, e.recorded[:, 0, j], color="black", lw=1.5, label="recorded leader")
        ax.plot(e.times_s, e.predicted[:, 0, j], color="tab:blue", lw=1, label="predicted (t)")
        if k > 0 and len(e) > k:
            ax.plot(e.times_s[k:], e.predicted[:-k, k, j], color="tab:orange", lw=1, ls="--",
                    label=f"predicted {k} steps ahead")
        ax.set_ylabel(f"{name}\n{'m' if name == 'gripper' else 'rad'}", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time in episode (s)")
    figure.suptitle(f"{e.bag.name}: per-joint L1 " + ", ".join(
        f"{n} {v:.3f}" for n, v in zip(names, e.per_joint_l1(), strict=True)), fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
