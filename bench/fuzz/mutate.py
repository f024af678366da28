"""Seeded input generators: byte-level mutation of valid inputs, and structural mutation of
parsed YAML/JSON documents (wrong types, boundary values, deep nesting, dropped keys).

Every case is generated from ``case_rng(seed, target, index)`` alone, so any case can be
regenerated (to print a hang's input, or to resume a worker after a crash) without running the
ones before it.
"""
from __future__ import annotations

import copy
import json
import os
import random
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

BOUNDARY_BYTES = (0x00, 0x01, 0x7F, 0x80, 0xFE, 0xFF)
BOUNDARY_VALUES: tuple[Any, ...] = (
    0, -1, 1, 2**31, -(2**31) - 1, 2**63, 2**64, 10**400, 1e308, -1e308, 1e-320,
    float("inf"), float("-inf"), float("nan"), "", "x" * 5000, " ", "\x00", "\udcff", None,
    True, False, [], {}, [None], {"": None},
)
# A YAML "billion laughs": nine levels of nine aliases, 9**9 items to whoever walks it.
LAUGHS = b"x0: &b0 [" + b", ".join([b"l"] * 9) + b"]\n" + b"".join(
    b"x%d: &b%d [%s]\n" % (i, i, b", ".join([b"*b%d" % (i - 1)] * 9)) for i in range(1, 9))
YAML_TOKENS = (
    b"\n  - ", b": ", b"\n? [a, b]\n: 1\n", b"[" * 3000, b"{a: " * 40, b"&a ", b"*a", b"<<: *a",
    b".inf", b"-.inf", b".nan", b"9" * 400, b"~", b"!!binary ", b"!!set {a, b}", b"'", b'"',
    b"\t", b"\xff\xfe", b"\x00", b"---\n", b"...\n", b"2001-12-14", b"x" * 300, b"/" * 40,
    LAUGHS,
)
JSON_TOKENS = (b"[" * 3000, b"{", b"}", b'"', b"\\u0000", b"\\ud800", b"NaN", b"Infinity",
               b"-0", b"1e999", b"9" * 400, b"null", b"true", b",", b":", b"\xff")


def case_rng(seed: int, target: str, index: int) -> random.Random:
    return random.Random(f"{seed}/{target}/{index}")


def random_bytes(rng: random.Random, max_len: int) -> bytes:
    return rng.randbytes(rng.randint(0, max_len))


def mutate_bytes(rng: random.Random, data: bytes, corpus: Sequence[bytes] = (),
                 tokens: Sequence[bytes] = (), max_ops: int = 4) -> bytes:
    """1..max_ops of: bit flip, boundary byte, insert/delete/duplicate a run, truncate,
    splice with another corpus item, insert a format token."""
    out = bytearray(data)
    for _ in range(rng.randint(1, max_ops)):
        op = rng.randrange(8)
        pos = rng.randint(0, len(out))
        if op == 0 and out:
            out[pos % len(out)] ^= 1 << rng.randrange(8)
        elif op == 1 and out:
            out[pos % len(out)] = rng.choice(BOUNDARY_BYTES)
        elif op == 2:
            out[pos:pos] = rng.randbytes(rng.randint(1, 4))
        elif op == 3:
            del out[pos:pos + rng.randint(1, 8)]
        elif op == 4:
            del out[pos:]
        elif op == 5 and corpus:
            other = rng.choice(corpus)
            cut = rng.randint(0, len(other))
            out[pos:] = other[cut:]
        elif op == 6:
            run = out[pos:pos + rng.randint(1, 16)]
            out[pos:pos] = run * rng.randint(1, 4)
        elif tokens:
            out[pos:pos] = rng.choice(tokens)
    return bytes(out)


# --- documents -----------------------------------------------------------------------------------

def _paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every node of a parsed document, as the key/index path leading to it."""
    found = [prefix]
    if isinstance(doc, dict):
        for key, value in doc.items():
            found += _paths(value, (*prefix, key))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            found += _paths(value, (*prefix, i))
    return found


def _nested(rng: random.Random, leaf: Any) -> Any:
    """``leaf`` a few levels down (deeper nesting, past what dumping allows, comes from tokens)."""
    for _ in range(rng.choice((2, 20, 150))):
        leaf = [leaf] if rng.random() < 0.5 else {"k": leaf}
    return leaf


def _retyped(rng: random.Random, value: Any) -> Any:
    """The same content as another type (a number as a string, a scalar in a list, ...)."""
    choices: list[Callable[[], Any]] = [
        lambda: str(value), lambda: [value], lambda: {"value": value}, lambda: None,
        lambda: bool(value) if not isinstance(value, (dict, list)) else value,
    ]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        choices += [lambda: -value, lambda: value * 10**rng.randint(1, 30), lambda: float(value)]
    if isinstance(value, str):
        choices += [lambda: value * rng.randint(2, 400), lambda: value[: rng.randint(0, 3)]]
    return rng.choice(choices)()


def mutate_document(rng: random.Random, doc: Any, max_ops: int = 3) -> Any:
    """A deep copy of ``doc`` with 1..max_ops structural changes at random nodes."""
    doc = copy.deepcopy(doc)
    for _ in range(rng.randint(1, max_ops)):
        path = rng.choice(_paths(doc))
        if not path:
            doc = _replace(rng, doc)
            continue
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        op = rng.randrange(4)
        if op == 0 and isinstance(parent, dict):
            del parent[key]
        elif op == 0:
            parent.pop(key)
        elif op == 1 and isinstance(parent, dict):
            parent[rng.choice(("unknown", key + "_x" if isinstance(key, str) else 99))] = \
                rng.choice(BOUNDARY_VALUES)
        else:
            parent[key] = _replace(rng, parent[key])
    return doc


def _replace(rng: random.Random, value: Any) -> Any:
    roll = rng.random()
    if roll < 0.45:
        return rng.choice(BOUNDARY_VALUES)
    if roll < 0.9:
        return _retyped(rng, value)
    return _nested(rng, value)


class Documents:
    """Cases from a set of valid YAML or JSON files: half byte mutations of a file, half
    structural mutations of its parsed document, dumped again."""

    def __init__(self, files: Sequence[Path], *, as_json: bool = False) -> None:
        self.corpus = [p.read_bytes() for p in files]
        if not self.corpus:
            raise FileNotFoundError("no valid files to mutate")
        self.as_json = as_json
        self.tokens = JSON_TOKENS if as_json else YAML_TOKENS
        self.docs = [(json.loads if as_json else yaml.safe_load)(t) for t in self.corpus]
        self._references = self.corpus + [self.dump(doc) for doc in self.docs]

    def dump(self, doc: Any) -> bytes:
        text = (json.dumps(doc, indent=2) if self.as_json
                else yaml.safe_dump(doc, sort_keys=False, allow_unicode=True))
        return text.encode("utf-8", "surrogateescape")

    def show(self, case: bytes, limit: int = 160) -> str:
        """Where ``case`` departs from the valid file (or its dump) it is closest to."""
        at = max(len(os.path.commonprefix([valid, case])) for valid in self._references)
        start = max(0, at - 40)
        return f"{len(case)} bytes, from byte {start}: {case[start:start + limit]!r}"

    def __call__(self, rng: random.Random) -> bytes:
        if rng.random() < 0.5:
            return mutate_bytes(rng, rng.choice(self.corpus), self.corpus, self.tokens)
        try:
            return self.dump(mutate_document(rng, rng.choice(self.docs)))
        except (RecursionError, UnicodeEncodeError, ValueError):
            return rng.choice(self.corpus)
