"""Evaluation report: success rate and mean TCR per method, task and condition.

The table has the layout of the paper's real-world results: one row per method; for each
condition (seen, then unseen) and each task, a success-rate and a TCR column. The same numbers
go out as CSV (one row per method x condition x task) and as a grouped bar chart (PNG).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from audio_vla_core.errors import AudioVlaError
from audio_vla_core.tcr.bags import EpisodeResult
from audio_vla_core.tcr.scoring import TASKS

CONDITIONS = ("seen", "unseen")  # the paper's order; any other condition follows, sorted
MISSING = "–"


@dataclass(frozen=True)
class Cell:
    method: str
    condition: str
    task: str
    episodes: int
    successes: int
    mean_tcr: float

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes


@dataclass(frozen=True)
class Report:
    cells: dict[tuple[str, str, str], Cell]  # (method, condition, task) -> cell
    methods: tuple[str, ...]
    conditions: tuple[str, ...]
    tasks: tuple[str, ...]

    def columns(self) -> list[tuple[str, str]]:
        """(condition, task) pairs that have at least one episode, condition-major."""
        return [
            (condition, task)
            for condition in self.conditions
            for task in self.tasks
            if any((m, condition, task) in self.cells for m in self.methods)
        ]


def _ordered(values: Iterable[str], preferred: Sequence[str]) -> tuple[str, ...]:
    present = set(values)
    return tuple(v for v in preferred if v in present) + tuple(sorted(present - set(preferred)))


def aggregate(results: Sequence[EpisodeResult]) -> Report:
    """Group episodes; methods keep the order in which they first appear."""
    groups: dict[tuple[str, str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.method, r.condition, r.task), []).append(r)
    cells = {
        key: Cell(
            *key,
            episodes=len(group),
            successes=sum(r.success for r in group),
            mean_tcr=sum(r.tcr for r in group) / len(group),
        )
        for key, group in groups.items()
    }
    return Report(
        cells=cells,
        methods=tuple(dict.fromkeys(r.method for r in results)),
        conditions=_ordered((r.condition for r in results), CONDITIONS),
        tasks=_ordered((r.task for r in results), tuple(TASKS)),
    )


def markdown(report: Report) -> str:
    columns = report.columns()
    header = ["Method"] + [
        f"{task} {condition} {metric}" for condition, task in columns for metric in ("SR", "TCR")
    ]
    lines = [
        "| " + " | ".join(header) + " |",
        "|---" + "|---:" * (len(header) - 1) + "|",
    ]
    for method in report.methods:
        row = [method]
        for condition, task in columns:
            cell = report.cells.get((method, condition, task))
            if cell is None:
                row += [MISSING, MISSING]
            else:
                row += [
                    f"{100 * cell.success_rate:.0f} % ({cell.successes}/{cell.episodes})",
                    f"{cell.mean_tcr:.2f}",
                ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def csv_text(report: Report) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(
        ["method", "condition", "task", "episodes", "successes", "success_rate", "mean_tcr"]
    )
    for method in report.methods:
        for condition in report.conditions:
            for task in report.tasks:
                cell = report.cells.get((method, condition, task))
                if cell is not None:
                    writer.writerow([method, condition, task, cell.episodes, cell.successes,
                                     f"{cell.success_rate:.4f}", f"{cell.mean_tcr:.4f}"])
    return out.getvalue()


def bar_chart(report: Report, path: Path) -> None:
    """Two panels (success rate, mean TCR); groups are task x condition, bars are methods,
    each labelled with its value (a group a method has no episodes in has no bar)."""
    try:
        import matplotlib
    except ImportError:
        raise AudioVlaError(
            "the bar chart needs matplotlib (pip install matplotlib), or pass --no-chart"
        ) from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    columns = report.columns()
    x = np.arange(len(columns))
    width = 0.8 / max(len(report.methods), 1)
    figure, axes = plt.subplots(1, 2, figsize=(max(6.0, 1.6 * len(columns) + 3), 3.6),
                                sharey=True, layout="constrained")
    for ax, title, metric in (
        (axes[0], "Success rate", lambda c: c.success_rate),
        (axes[1], "Mean TCR", lambda c: c.mean_tcr),
    ):
        for i, method in enumerate(report.methods):
            cells = [report.cells.get((method, condition, task)) for condition, task in columns]
            values = [metric(c) if c is not None else float("nan") for c in cells]
            bars = ax.bar(x + (i - (len(report.methods) - 1) / 2) * width, values, width,
                          label=method)
            ax.bar_label(bars, fmt="%.2f", fontsize="x-small", padding=1)
        ax.set_title(title)
        ax.set_xticks(x, [f"{task}\n{condition}" for condition, task in columns])
        ax.set_ylim(0, 1.12)
        ax.grid(axis="y", alpha=0.3)
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside upper center",
                  ncols=len(report.methods), fontsize="small")
    figure.savefig(path, dpi=120)
    plt.close(figure)
