"""The command-line targets: damaged inputs through `audio-vla` subprocesses.

A case fails with a traceback (stderr or stdout holds one; counted by exception class), an exit
code outside what the command documents (0, 2, and 1 for `bag check`'s "problems found" and
`bag recover`'s "chunks lost"), or a hang (past its timeout, killed). `bag check` must report
every damaged bag (exit 2, or exit 1 with a problem line the intact bag does not have);
`bag recover` must not call a damaged bag "complete" and must keep every message of the chunks
the damage left alone.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import damage
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mutate import case_rng
from report import Result
from runner import limit_memory

_TRACEBACK = "Traceback (most recent call last)"
_EXCEPTION = re.compile(r"^([A-Za-z_][\w.]*(?:Error|Exception|Exit|Interrupt|Warning|Found)\w*)"
                        r"(?::|$)", re.M)


@dataclass(frozen=True)
class Outcome:
    rc: int | None  # None: killed at the timeout
    out: str
    err: str


class Cli:
    """Runs `python -m audio_vla_core.cli.main` on the checkout under test."""

    def __init__(self, root: Path, paths: Sequence[str], tmp: Path) -> None:
        self.root, self.tmp = root, tmp
        self.env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths), "COLUMNS": "120"}

    def __call__(self, args: Sequence[str], timeout: float) -> Outcome:
        proc = subprocess.Popen(
            [sys.executable, "-m", "audio_vla_core.cli.main", *args], cwd=self.tmp,
            env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            errors="replace", start_new_session=True, preexec_fn=limit_memory)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            return Outcome(None, out, err)
        return Outcome(proc.returncode, out, err)


    def code(self) -> str:
        """Where the subprocesses import the package from."""
        return subprocess.run(
            [sys.executable, "-c", "import audio_vla_core; print(audio_vla_core.__file__)"],
            env=self.env, capture_output=True, text=True, check=True).stdout.strip()


def record(result: Result, label: str, outcome: Outcome, allowed: tuple[int, ...] = (0, 2)
           ) -> bool:
    """Count one case: hang, traceback (by the exception's class), exit code out of ``allowed``;
    True if it ended without a traceback."""
    result.cases += 1
    if outcome.rc is None:
        result.hangs += 1
        result.example("hang", label)
        return False
    text = outcome.err + "\n" + outcome.out
    if _TRACEBACK in text:
        names = _EXCEPTION.findall(text[text.rindex(_TRACEBACK):])
        cls = names[-1].rsplit(".", 1)[-1] if names else "Traceback"
        result.crashes[cls] += 1
        last = [line for line in outcome.err.strip().splitlines() if line.strip()][-1:] or [""]
        result.example(cls, f"{label}: {last[0][:160]}")
    if outcome.rc not in allowed:
        result.bad_exits[str(outcome.rc)] += 1
        result.example(f"exit {outcome.rc}", label)
    return _TRACEBACK not in text


def readable_messages(folder: Path) -> int:
    """Messages a plain stream reader gets from the folder's .mcap files (CRCs checked),
    up to the first record it cannot read."""
    count = 0
    for path in sorted(folder.glob("*.mcap")):
        try:
            with path.open("rb") as f:
                for rec in StreamReader(f, skip_magic=False, validate_crcs=True).records:
                    count += isinstance(rec, Message)
        except Exception:  # any unreadable record ends what a reader gets from the file
            pass
    return count


def _problem_lines(out: str) -> set[str]:
    """Lines of `bag check` output outside its table (title, coverage, problems)."""
    return {line.strip() for line in out.splitlines()
            if line.strip() and line.lstrip()[:1] not in "┏┃┡│└─╭╰━┗┛┓"}


def _reported(check: Outcome, baseline: set[str]) -> bool:
    """`bag check` refused the bag, or found problems the intact bag does not have."""
    return check.rc == 2 or check.rc == 1 and bool(_problem_lines(check.out) - baseline)


# --- suites --------------------------------------------------------------------------------------

def bags(cli: Cli, seed: int, quick: bool) -> list[Result]:
    """Damaged copies of the sample bag through info, check, the dataset (LeRobot export),
    recover, and check again on what recover left."""
    sample = damage.SampleBag(next((cli.root / "bags" / "samples").iterdir()))
    names = ("bag info", "bag check", "export lerobot (dataset)", "bag recover",
             "bag check (recovered)")
    rows = {n: Result(n, cli=True) for n in names}
    bag = cli.tmp / "bag"
    baseline: set[str] = set()  # the intact bag's problems: the first case
    for name, make in sample.cases(lambda i: case_rng(seed, "cli-bags", i), quick):
        found = make(bag)
        label = f"{name}: {found.label}"
        record(rows["bag info"], label, cli(["bag", "info", str(bag)], 60))
        check = cli(["bag", "check", str(bag)], 120)
        clean = record(rows["bag check"], label, check, (0, 1, 2))
        if name == "intact":
            baseline = _problem_lines(check.out)
        elif found.damaged and clean and not _reported(check, baseline):
            rows["bag check"].silent["MissedDamage"] += 1
            rows["bag check"].example("MissedDamage", f"{label} (exit {check.rc})")
        shutil.rmtree(cli.tmp / "export", ignore_errors=True)
        record(rows["export lerobot (dataset)"], label,
               cli(["export", "lerobot", str(bag), str(cli.tmp / "export")], 180))
        recover = cli(["bag", "recover", str(bag)], 120)
        record(rows["bag recover"], label, recover, (0, 1, 2))
        if found.damaged and recover.rc == 0 and "was complete" in recover.out:
            rows["bag recover"].silent["ClaimsComplete"] += 1
            rows["bag recover"].example("ClaimsComplete", label)
        kept = readable_messages(bag)
        if kept < found.intact:
            rows["bag recover"].silent["LostIntactMessages"] += 1
            rows["bag recover"].example("LostIntactMessages",
                                        f"{label}: {kept} of {found.intact} readable")
        record(rows["bag check (recovered)"], label, cli(["bag", "check", str(bag)], 120),
               (0, 1, 2))
    return list(rows.values())


def checkpoints(cli: Cli, seed: int, quick: bool) -> list[Result]:
    """Damaged copies of checkpoints/sim-tiny through `replay --evaluate` on the sample bag."""
    result = Result("replay --evaluate", cli=True)
    sample = next((cli.root / "bags" / "samples").iterdir())
    ckpt = cli.tmp / "checkpoint"
    for label, make in damage.checkpoint_cases(
            cli.root / "checkpoints" / "sim-tiny", lambda i: case_rng(seed, "cli-ckpt", i), quick):
        make(ckpt)
        record(result, label, cli(["replay", str(sample), "--evaluate", str(ckpt), "--out",
                                   str(cli.tmp / "eval")], 300))
    return [result]


def profiles(cli: Cli, seed: int, quick: bool) -> list[Result]:
    """Hard and mutated profiles through `up PROFILE --list` (parses, starts nothing)."""
    result = Result("up --list", cli=True)
    workspace = cli.root / "ros2_ws"
    path = cli.tmp / "profile.yaml"
    for label, text, extra in damage.profile_cases(
            workspace, lambda i: case_rng(seed, "cli-profile", i), quick):
        path.write_bytes(text)
        record(result, label, cli(["up", str(path), "--list", "--workspace", str(workspace),
                                   *extra], 60))
    return [result]


def images(cli: Cli, seed: int, quick: bool) -> list[Result]:
    """Odd images and arguments through `tcr whiteboard`."""
    result = Result("tcr whiteboard", cli=True)
    for label, files, extra in damage.image_cases(quick):
        for name, data in files.items():
            (cli.tmp / name).write_bytes(data)
        record(result, label, cli(["tcr", "whiteboard", "--before", str(cli.tmp / "before.png"),
                                   "--after", str(cli.tmp / "after.png"), *extra], 60))
    return [result]


SUITES: dict[str, Callable[[Cli, int, bool], list[Result]]] = {
    "bags": bags, "checkpoints": checkpoints, "profiles": profiles, "images": images,
}


def run_suite(name: str, root: Path, paths: Sequence[str], seed: int, quick: bool
              ) -> list[Result]:
    with tempfile.TemporaryDirectory(prefix=f"fuzz-cli-{name}-") as tmp:
        cli = Cli(root, paths, Path(tmp))
        code = cli.code()
        if not code.startswith(str(root)):
            raise RuntimeError(f"the command line imports {code}, not the checkout under {root}")
        rows = SUITES[name](cli, seed, quick)
    for row in rows:
        row.code = code
    return rows
