"""`audio-vla train` end to end on recorded-format bags: tiny preset on the CPU.

One 30-step run (checkpoints at 15 and 30) is shared by the tests; the resume and DDP tests
restart from its step-15 state and must land on its step-30 (or step-15) weights.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from episode_bags import EpisodeBag
from mcap.reader import make_reader
from safetensors.torch import load_file

from audio_vla_core.data.dataset import EpisodeDataset
from audio_vla_core.data.discovery import find_bags
from audio_vla_core.data.index import build_index
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.data.split import split_episodes
from audio_vla_core.data.stats import DatasetStats
from audio_vla_core.model.config import preset
from audio_vla_core.model.policy import Policy

pytestmark = pytest.mark.slow
STEPS = 30


def train_args(bags: Path, out: Path) -> list[str]:
    return ["train", "--data", str(bags), "--out", str(out), "--steps", str(STEPS),
            "--batch-size", "4", "--lr", "3e-4", "--device", "cpu",
            "--set", "val_every=10", "--set", "save_every=15", "--set", "log_every=1",
            "--set", "val_fraction=0.25", "--set", "val_samples=24", "--set", "num_workers=1",
            "--set", "augment=false", "--set", f"index_cache={out.parent / 'index'}"]


def metrics(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def weights(checkpoint: Path) -> dict[str, torch.Tensor]:
    return load_file(checkpoint / "model.safetensors")


@pytest.fixture(scope="module")
def run(cli, bags: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    out = tmp_path_factory.mktemp("train") / "run"
    result = cli(*train_args(bags, out))
    assert result.returncode == 0, result.stderr[-3000:]
    return out, result


def test_progress_summary_and_checkpoints(run):
    out, result = run
    assert f"trained steps 0 -> {STEPS}" in result.stdout and "steps/s" in result.stdout
    assert "loss=" in result.stderr and "lr=" in result.stderr and "steps_per_s=" in result.stderr
    assert sorted(p.name for p in out.glob("step-*")) == ["step-000015", "step-000030"]
    log = metrics(out)
    assert [r["step"] for r in log if "loss" in r] == list(range(1, STEPS + 1))


def test_validation_l1_is_reported_and_falls(run):
    out, result = run
    val = [(r["step"], r["val_l1"]) for r in metrics(out) if "val_l1" in r]
    assert [s for s, _ in val] == [0, 10, 20, 30]
    assert val[-1][1] < val[0][1]
    assert "validation L1: step 0:" in result.stdout


def test_the_checkpoint_loads_in_the_policy(run, bags):
    out, _ = run
    checkpoint = out / f"step-{STEPS:06d}"
    spec = DatasetSpec.for_model(preset("tiny"))
    episodes = [build_index(b, spec) for b in find_bags([str(bags)])]
    train_episodes, _ = split_episodes(episodes, 0.25)
    sample = EpisodeDataset(episodes, spec)[20]
    policy = Policy.from_checkpoint(checkpoint, "cpu")
    actions = policy.predict(sample.observation())
    assert actions.shape == (25, 7) and np.isfinite(actions).all()
    np.testing.assert_array_equal(actions, Policy.from_checkpoint(checkpoint).predict(
        sample.observation()))
    # un-normalised with the training episodes' bounds, so inside them
    stats = DatasetStats.of(train_episodes).norm_stats()
    normalizer = policy.model.normalizer
    np.testing.assert_array_equal(normalizer.action_min.numpy(), stats.action_min)
    np.testing.assert_array_equal(normalizer.proprio_max.numpy(), stats.proprio_max)
    assert (actions >= stats.action_min - 1e-6).all() and (actions <= stats.action_max + 1e-6).all()


def test_resume_continues_the_step_count_and_schedule_exactly(cli, run, tmp_path):
    out, _ = run
    resumed = tmp_path / "run"  # as if the run had died after step 30's log, before its save
    shutil.copytree(out, resumed, ignore=shutil.ignore_patterns("step-000030"))
    result = cli("train", "--resume", "--out", str(resumed))
    assert result.returncode == 0, result.stderr[-3000:]
    assert "trained steps 15 -> 30" in result.stdout

    def timeless(log: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k != "steps_per_s"} for r in log]

    # the same log line for line (losses, lrs, validation L1): no step repeated or skipped
    assert timeless(metrics(resumed)) == timeless(metrics(out))
    final, straight = weights(resumed / "step-000030"), weights(out / "step-000030")
    assert final.keys() == straight.keys()
    for name, tensor in straight.items():
        torch.testing.assert_close(final[name], tensor, rtol=0, atol=0, msg=name)


def test_two_ddp_processes_take_the_same_steps_as_one(cli, bags, tmp_path):
    # The audio trunk is frozen here: its BatchNorm would otherwise normalise each process's
    # half batch on its own (SyncBatchNorm, used on GPUs, does not run on the CPU).
    frozen_audio = ["--set", "ablation=no_audio_lora", "--stop-at", "6"]
    single = cli(*train_args(bags, tmp_path / "one"), *frozen_audio)
    torchrun = str(Path(sys.executable).parent / "torchrun")
    ddp = cli(*train_args(bags, tmp_path / "ddp"), *frozen_audio,
              launcher=(torchrun, "--standalone", "--nproc_per_node", "2", "-m"))
    assert single.returncode == 0 and ddp.returncode == 0, ddp.stderr[-3000:]
    assert ddp.stdout.count("trained steps 0 -> 6") == 1  # printed by rank 0 only
    losses = [[r["loss"] for r in metrics(tmp_path / run) if "loss" in r] for run in ("one", "ddp")]
    np.testing.assert_allclose(losses[1], losses[0], rtol=1e-5)
    mine, one = weights(tmp_path / "ddp" / "step-000006"), weights(tmp_path / "one" / "step-000006")
    for name, tensor in one.items():
        torch.testing.assert_close(mine[name], tensor, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize(("args", "message"), [
    (["--data", "/nonexistent/bags"], "/nonexistent/bags: no such bag folder"),
    (["--set", "bach_size=4"], "unknown key 'bach_size' (did you mean 'batch_size'?)"),
    (["--preset", "huge"], "unknown model preset 'huge'"),
])
def test_user_mistakes_are_one_line_and_exit_2(cli, bags, tmp_path, args, message):
    result = cli("train", "--data", str(bags), "--out", str(tmp_path / "r"), *args)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_a_bag_without_leader_states_is_named(cli, tmp_path):
    EpisodeBag(leader=None).write(tmp_path / "bags" / "ep")
    result = cli("train", "--data", str(tmp_path / "bags"), "--out", str(tmp_path / "r"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "has no /teleop/leader_joint_states" in result.stderr


def test_an_existing_run_needs_resume_and_a_resume_keeps_its_config(cli, run, bags):
    out, _ = run
    again = cli(*train_args(bags, out))
    assert again.returncode == 2 and "already has checkpoints; pass --resume" in again.stderr
    changed = cli("train", "--resume", "--out", str(out), "--lr", "0.5")
    assert changed.returncode == 2 and "these differ from it: lr" in changed.stderr


def test_a_damaged_chunk_is_left_out_with_one_warning_and_counted(cli, tmp_path):
    folder = tmp_path / "bags" / "ep"
    EpisodeBag(chunk_bytes=256 * 1024).write(folder)
    path = next(folder.glob("*.mcap"))
    with path.open("rb") as f:
        chunk = sorted(make_reader(f).get_summary().chunk_indexes,
                       key=lambda c: c.chunk_start_offset)[1]
    data = bytearray(path.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    result = cli("train", "--data", str(tmp_path / "bags"), "--out", str(tmp_path / "r"),
                 "--steps", "1", "--batch-size", "2", "--device", "cpu",
                 "--set", "val_fraction=0", "--set", "num_workers=0", "--set", "val_every=0")
    assert result.returncode == 0, result.stderr[-3000:]
    warnings = [line for line in result.stderr.splitlines() if "is damaged" in line]
    assert len(warnings) == 1 and f"chunk 1 (byte {chunk.chunk_start_offset})" in warnings[0]
    assert "1 damaged bag chunk(s) left out" in result.stdout

