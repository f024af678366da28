"""A target's figures and the campaign's table."""
from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field


@dataclass
class Result:
    """What one target did. ``crashes`` counts exceptions other than the documented ones (for a
    command line: tracebacks) by class; ``silent`` counts wrongly accepted inputs and damage
    passed as sound; ``bad_exits`` counts exit codes by value (command lines only)."""

    target: str
    cli: bool = False
    cases: int = 0
    crashes: Counter[str] = field(default_factory=Counter)
    silent: Counter[str] = field(default_factory=Counter)
    bad_exits: Counter[str] = field(default_factory=Counter)
    hangs: int = 0
    examples: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    code: str = ""

    def example(self, key: str, text: str) -> None:
        self.examples.setdefault(key, text)


def _classes(counts: Counter[str]) -> str:
    return ", ".join(f"{name} {n}" for name, n in counts.most_common()) or "-"


def print_table(results: Sequence[Result]) -> None:
    header = ("target", "cases", "crashes", "hangs", "bad exit", "silent", "by class")
    rows = [header]
    for r in results:
        rows.append((
            r.target, f"{r.cases:,}", str(sum(r.crashes.values())), str(r.hangs),
            str(sum(r.bad_exits.values())) if r.cli else "-", str(sum(r.silent.values())),
            "; ".join(part for part in (
                _classes(r.crashes) if r.crashes else "",
                f"exit {_classes(r.bad_exits)}" if r.bad_exits else "",
                _classes(r.silent) if r.silent else "") if part) or "-",
        ))
    widths = [max(len(row[i]) for row in rows) for i in range(len(header) - 1)]
    for row in rows:
        cells = [row[0].ljust(widths[0])]
        cells += [c.rjust(w) for c, w in zip(row[1:-1], widths[1:], strict=True)]
        print("  ".join([*cells, row[-1]]))
    print("\nfirst example of each class:")
    for r in results:
        for key, text in r.examples.items():
            print(f"  {r.target} {key}: {text}")
