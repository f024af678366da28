"""`audio-vla tcr whiteboard`, `audio-vla tcr scale` and `audio-vla report` as a user runs them."""

from __future__ import annotations

import re
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from tcr_bags import episode_bag, score, write_bag
from tcr_boards import (
    CORNERS,
    Scene,
    draw_marks,
    eraser_over_ink,
    render_board,
    to_camera,
    wipe_left,
)
from tcr_support import cli_cmd


def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(cli_cmd(*args), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    """A before and after photo (40 % erased, the eraser left on the board) as PNG files."""
    folder = tmp_path_factory.mktemp("photos")
    labels = draw_marks(seed=5)
    erased, truth = wipe_left(labels, 0.4)
    before = to_camera(render_board(labels), Scene(seed=1))
    after = to_camera(render_board(labels, erased, (eraser_over_ink(labels, erased),)),
                      Scene(seed=2, gain=0.92))
    paths = folder / "before.png", folder / "after.png"
    for path, image in zip(paths, (before, after), strict=True):
        cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return (*paths, truth)


@pytest.mark.parametrize("given", [True, False])
def test_whiteboard_prints_progress_target_and_tcr(photos, given) -> None:
    before, after, truth = photos
    corners = ["--corners", ",".join(f"{v:g}" for v in CORNERS.ravel())] if given else []
    done = run("tcr", "whiteboard", "--before", str(before), "--after", str(after), *corners)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith(f"board corners ({'given' if given else 'detected'}): (")
    assert re.fullmatch(r"marks at start: \d+\.\d\d cm\^2 \(red, black\)", lines[1])
    summary = re.fullmatch(
        r"EAWM: progress (\S+) / (\S+) cm\^2, TCR (\S+), no success \((\d+) of \d+ cells "
        r"occluded\)", lines[2])
    assert summary, lines[2]
    progress, target, tcr = (float(summary[i]) for i in (1, 2, 3))
    assert tcr == pytest.approx(truth, abs=0.03)
    assert progress / target == pytest.approx(tcr, abs=1e-3) and int(summary[4]) > 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--after", "{after}", "--before", "/nope.png"),
         "cannot read image /nope.png: No such file or directory"),
        (("--before", "{after}", "--after", "{bogus}"), "cannot read image {bogus}: not an image"),
        (("--before", "{before}", "--after", "{after}", "--corners", "1,2,3"),
         "board corners need 8 numbers"),
        (("--before", "{before}", "--after", "{after}", "--markers", "red,teal"),
         "marker colour 'teal'"),
        (("--before", "{before}", "--after", "{after}", "--board-mm", "60cm"),
         "--board-mm must be WIDTHxHEIGHT"),
        (("--before", "{blank}", "--after", "{blank}"), "no whiteboard found"),
    ],
)
def test_whiteboard_errors_are_one_line(photos, tmp_path, args, message) -> None:
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640, 3), 100, np.uint8))
    bogus = tmp_path / "notes.png"
    bogus.write_text("not a picture")
    names = {"before": photos[0], "after": photos[1], "blank": blank, "bogus": bogus}
    done = run("tcr", "whiteboard", *(a.format(**names) for a in args))
    assert done.returncode == 2
    assert done.stderr.startswith(f"audio-vla tcr: error: {message.format(**names)}"), (
        done.stderr)
    assert len(done.stderr.strip().splitlines()) == 1


def test_scale_scores_the_settled_grams_removed(pty_scale) -> None:
    weight = {"line": "ST,GS,+ 101.20 g"}
    scale = pty_scale(lambda n: weight["line"], rate_hz=25)
    proc = subprocess.Popen(
        cli_cmd("tcr", "scale", "--port", str(scale.path), "--target-grams", "5",
                "--duration", "3"), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.6)
    weight["line"] = "US,GS,+  80.00 g"
    time.sleep(0.3)
    weight["line"] = "ST,GS,+  96.30 g"
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    lines = out.splitlines()
    assert re.fullmatch(rf"scale {scale.path} \(9600 8N1, status\): \d+ readings, 0 rejected "
                        r"lines, 0 disconnects", lines[0])
    assert lines[1] == "settled weight: start 101.20 g, end 96.30 g"
    assert lines[2] == "S5GO: progress 4.90 / 5.00 g, TCR 0.980, success"


def test_scale_without_a_settled_reading_says_what_to_check(pty_scale) -> None:
    scale = pty_scale(lambda n: "+0005.00 g", rate_hz=25)  # plain lines, read as 'status'
    done = run("tcr", "scale", "--port", str(scale.path), "--duration", "1")
    assert done.returncode == 2
    warning, error = done.stderr.splitlines()
    assert re.fullmatch(r"audio-vla tcr: warning: rejected 1 line\(s\) from \S+, last "
                        r"'\+0005.00 g': malformed \(format status\)", warning)
    assert re.fullmatch(r"audio-vla tcr: error: no settled reading from \S+ in 1 s \(check "
                        r"--format and --baud; last rejected line: '\+0005.00 g': malformed\)",
                        error)
    missing = run("tcr", "scale", "--port", "/dev/no-scale", "--duration", "1")
    assert missing.returncode == 2
    assert missing.stderr.startswith("audio-vla tcr: error: cannot open scale port /dev/no-scale")


def test_report_writes_markdown_csv_and_chart(tmp_path) -> None:
    bags = tmp_path / "bags"
    episode_bag(bags, "a", "audio-vla", "seen", "EAWM", 0.9, True)
    episode_bag(bags, "b", "audio-vla", "unseen", "S5GO", 0.5, False, **{
        "audio_vla.success": "true"})
    (bags / "c").mkdir()
    (bags / "c" / "metadata.yaml").write_text("not: [a bag")
    done = run("report", str(bags), "--out", str(tmp_path / "out" / "eval"))
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("| Method | EAWM seen SR | EAWM seen TCR | S5GO unseen SR |")
    assert "| audio-vla | 100 % (1/1) | 0.90 | 0 % (0/1) | 0.50 |" in done.stdout
    assert done.stdout.splitlines()[-1] == (
        f"2 episode(s) from 3 bag(s), 1 skipped; wrote {tmp_path}/out/eval.md, "
        f"{tmp_path}/out/eval.csv, {tmp_path}/out/eval.png")
    assert f"skipped: {bags}/c/metadata.yaml is not YAML" in done.stderr
    assert "operator's verdict differs from the score's: ep-b" in done.stderr
    assert (tmp_path / "out" / "eval.md").read_text() in done.stdout
    assert (tmp_path / "out" / "eval.csv").read_text().count("\n") == 3
    assert cv2.imread(str(tmp_path / "out" / "eval.png")) is not None


def test_report_with_nothing_to_score_fails(tmp_path) -> None:
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    done = run("report", str(tmp_path), "--no-chart")
    assert done.returncode == 2
    assert done.stderr.splitlines()[-1] == (
        "audio-vla report: error: none of the 1 bag(s) holds a scored episode")


HELP_SCRIPT = """
import sys
from audio_vla_core.cli import main as cli
cli.COMMANDS.setdefault("tcr", ("tcr", ""))
cli.COMMANDS.setdefault("report", ("report", ""))
for command in ("tcr", "report"):
    cli.build_parser(command)
print(sorted(m for m in ("cv2", "serial", "rosbags", "matplotlib") if m in sys.modules))
"""


def test_help_lists_the_subcommands_without_heavy_imports() -> None:
    done = run("tcr", "--help")
    assert done.returncode == 0 and "whiteboard" in done.stdout and "scale" in done.stdout
    assert run("report", "--help").returncode == 0
    imported = subprocess.run([sys.executable, "-c", HELP_SCRIPT], capture_output=True,
                              text=True, timeout=60)
    assert imported.stdout.strip() == "[]", imported.stderr


def test_report_defaults_fill_what_the_bags_lack(tmp_path) -> None:
    write_bag(tmp_path / "rec", [score("tcr-1", "S5GO", 0.8, False)],
              {"audio_vla.episode_id": "S5GO_20261213-222930", "audio_vla.task": "S5GO"})
    done = run("report", str(tmp_path), "--method", "teleop", "--condition", "seen",
               "--no-chart", "--out", str(tmp_path / "r"))
    assert done.returncode == 0, done.stderr
    assert "| teleop | 0 % (0/1) | 0.80 |" in done.stdout
    without = run("report", str(tmp_path / "rec"), "--no-chart", "--out", str(tmp_path / "r"))
    assert without.returncode == 2
    assert "has no 'audio_vla.method'" in without.stderr
