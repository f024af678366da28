"""Checked config dataclasses: every field's value against its type hint and declared bounds.

Configs come from JSON and YAML files, where ``"4096"``, ``true``, ``NaN`` or ``1e400`` are all
valid values; checking them where the config is built keeps them from failing deep inside torch
or transformers. bool is not an integer here, an integer is a fine float, floats are finite,
and integers fit in 64 bits (torch's sizes and seeds). Cheap: no torch, no transformers.
"""
from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import sys
import types
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple, Union, get_args, get_origin, get_type_hints

from audio_vla_core.errors import ConfigError

MAX_INT = 2**63 - 1
_SHOWN = 60  # characters of a rejected value quoted in a message


@dataclass(frozen=True)
class Bounds:
    """An interval a number must lie in (``low``/``high`` None: unbounded on that side)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def violated(self, value: float) -> str | None:
        """``">= 1"`` etc. for a value outside, None for one inside."""
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return f"{'>' if self.low_open else '>='} {_number(self.low)}"
        if self.high is not None and (value >= self.high if self.high_open else value > self.high):
            return f"{'<' if self.high_open else '<='} {_number(self.high)}"
        return None


def _number(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


SIZE = Bounds(1, MAX_INT)
COUNT = Bounds(0, MAX_INT)
POSITIVE = Bounds(0, low_open=True)
NON_NEGATIVE = Bounds(0)
FRACTION = Bounds(0, 1, high_open=True)


def bounded(bounds: Bounds, default: Any = dataclasses.MISSING) -> Any:
    """A dataclass field whose value (or each element, for a tuple) must lie in ``bounds``."""
    return dataclasses.field(default=default, metadata={"bounds": bounds})


def shown(value: Any) -> str:
    """A value as it appears in a JSON file, cut short for a one-line message."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        try:
            text = repr(value)
        except ValueError:  # an integer beyond Python's digit limit for str()
            text = f"<{type(value).__name__}>"
    return text if len(text) <= _SHOWN else text[:_SHOWN] + "..."


class _Form(NamedTuple):
    """A type hint taken apart once: ``kind`` is union, tuple (fixed length), list
    (``tuple[X, ...]``), dict or plain; ``args`` its parts (for a list, its item type)."""

    kind: str
    args: tuple


@functools.cache
def _form(tp: Any) -> _Form:
    args = get_args(tp)
    if get_origin(tp) in (Union, types.UnionType):
        return _Form("union", args)
    if get_origin(tp) is tuple:
        return _Form("list", args[:1]) if args[-1] is Ellipsis else _Form("tuple", args)
    if get_origin(tp) is dict:
        return _Form("dict", args)
    return _Form("plain", (tp,))


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _item_types(form: _Form, value: tuple) -> tuple | None:
    """The type of each item of a tuple ``value`` for a list or tuple form; None: wrong length."""
    if form.kind == "list":
        return form.args * len(value)
    return form.args if len(form.args) == len(value) else None


def conforms(tp: Any, value: Any) -> bool:
    """Whether ``value`` is of type ``tp`` (a field's type hint), tuples and dicts included."""
    form = _form(tp)
    if form.kind == "union":
        return any(conforms(option, value) for option in form.args)
    if form.kind in ("list", "tuple"):
        if not isinstance(value, tuple):
            return False
        items = _item_types(form, value)
        return items is not None and all(map(conforms, items, value))
    if form.kind == "dict":
        return isinstance(value, dict) and all(
            conforms(form.args[0], k) and conforms(form.args[1], v) for k, v in value.items())
    if tp is Any:
        return True
    if tp is type(None):
        return value is None
    if tp is int:
        return _is_int(value)
    if tp is float:
        return (_is_int(value) or isinstance(value, float)) and abs(value) <= sys.float_info.max
    return isinstance(value, tp)


_NAMES: dict[Any, tuple[str, str]] = {
    int: ("an integer", "integers"),
    float: ("a finite number", "finite numbers"),
    bool: ("true or false", "booleans"),
    str: ("a string", "strings"),
    type(None): ("null", "nulls"),
}


def describe(tp: Any, plural: bool = False) -> str:
    """``tuple[int, int]`` -> ``"a list of 2 integers"``: what a JSON/YAML value must be."""
    form = _form(tp)
    if form.kind == "union":
        return " or ".join(describe(option, plural) for option in form.args)
    if form.kind == "list":
        return f"a list of {describe(form.args[0], True)}"
    if form.kind == "tuple":
        return f"a list of {len(form.args)} {describe(form.args[0], True)}"
    if form.kind == "dict" and form.args[1] is not Any:
        return f"a mapping of names to {describe(form.args[1], True)}"
    if tp in _NAMES:
        return _NAMES[tp][plural]
    return "objects" if plural else "an object"


def _mismatch(name: str, tp: Any, value: Any) -> str | None:
    """What is wrong with ``value`` as a ``tp``, naming the list element at fault."""
    if conforms(tp, value):
        return None
    form = _form(tp)
    listed = form.kind in ("list", "tuple") and isinstance(value, tuple)
    items = _item_types(form, value) if listed else None
    if items is not None:
        for i, (t, v) in enumerate(zip(items, value, strict=True)):
            if not conforms(t, v):
                return _mismatch(f"{name}[{i}]", t, v)
    return f"{name} must be {describe(tp)}, got {shown(value)}"


def check_value(name: str, tp: Any, value: Any, bounds: Bounds | None = None) -> None:
    """A ConfigError naming ``name`` unless ``value`` is a ``tp`` within ``bounds``."""
    mismatch = _mismatch(name, tp, value)
    if mismatch:
        raise ConfigError(mismatch)
    if bounds is None or value is None:
        return
    items = enumerate(value) if isinstance(value, tuple) else [(None, value)]
    for i, item in items:
        wanted = bounds.violated(item)
        if wanted:
            where = name if i is None else f"{name}[{i}]"
            raise ConfigError(f"{where} must be {wanted}, got {shown(item)}")


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls)


class Checked:
    """Base of a frozen config dataclass: fields checked on construction, then :meth:`check`."""

    def __post_init__(self) -> None:
        hints = _hints(type(self))
        for f in dataclasses.fields(self):
            check_value(f.name, hints[f.name], getattr(self, f.name), f.metadata.get("bounds"))
        self.check()

    def check(self) -> None:
        """Constraints between fields; the field checks have passed."""


def unknown_keys(found: Mapping[Any, Any], known: list[str]) -> str | None:
    """``"unknown key 'bach_size' (did you mean 'batch_size'?)"``, or None if all are known."""
    unknown = sorted(str(k) for k in found if k not in known)
    if not unknown:
        return None
    named = []
    for key in unknown:
        close = difflib.get_close_matches(key, known, n=1)
        named.append(repr(key) + (f" (did you mean {close[0]!r}?)" if close else ""))
    return f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(named)}"


def from_data(cls: type, data: Any, where: str, *, complete: bool) -> Any:
    """A checked dataclass from parsed JSON/YAML: lists become tuples, objects dataclasses.

    ``complete`` requires every field (a file written by ``asdict``); otherwise absent fields
    take their defaults. Errors start with ``where``, the dotted path to ``data``.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where} must be an object, got {shown(data)}")
    names = [f.name for f in dataclasses.fields(cls)]
    problem = unknown_keys(data, names)
    if problem:
        raise ConfigError(f"{where}: {problem}")
    missing = [name for name in names if name not in data]
    if complete and missing:
        raise ConfigError(f"{where}: missing key{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(missing)}")
    hints = _hints(cls)
    kwargs = {key: _convert(hints[key], value, f"{where}.{key}", complete)
              for key, value in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from e


def _convert(tp: Any, value: Any, where: str, complete: bool) -> Any:
    """Lists to tuples and objects to dataclasses where ``tp`` wants them; the rest as is."""
    form = _form(tp)
    for option in form.args if form.kind == "union" else (tp,):
        kind = _form(option).kind
        if dataclasses.is_dataclass(option) and isinstance(value, Mapping):
            return from_data(option, value, where, complete=complete)
        if kind in ("list", "tuple") and isinstance(value, list | tuple):
            value = tuple(value)
            items = _item_types(_form(option), value)
            if items is None:
                return value
            return tuple(_convert(t, v, f"{where}[{i}]", complete)
                         for i, (t, v) in enumerate(zip(items, value, strict=True)))
        if kind == "dict" and isinstance(value, Mapping):
            return dict(value)
    return value
