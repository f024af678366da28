"""YAML loading that remembers where each mapping and key came from, for errors naming a line.

Launch files come from users, so the loader is strict and bounded: UTF-8 text of at most
``MAX_BYTES``, mappings keyed by unique strings, integers within 64 bits, no NUL or unpaired
surrogate in a string, and at most ``MAX_DEPTH`` levels and ``MAX_NODES`` values once aliases
are expanded (an alias bomb is refused before anything walks it). Every violation, like every
syntax error, is one `ConfigError` naming the file and line.
"""

from __future__ import annotations

import re
import reprlib
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from audio_vla_core.errors import ConfigError

MAX_BYTES = 1 << 20
MAX_DEPTH = 50
MAX_NODES = 100_000
_INT64 = 1 << 63
_SURROGATE = re.compile("[\ud800-\udfff]")
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 80
_REPR.maxlist = _REPR.maxdict = 8


def shown(value: Any) -> str:
    """``repr(value)``, shortened: error messages quote what users wrote, which may be huge."""
    return _REPR.repr(value)


class LineDict(dict):
    """A mapping that knows its own line and the line of each key (1-based)."""

    def __init__(self) -> None:
        super().__init__()
        self.line = 0
        self.key_lines: dict[str, int] = {}

    def line_of(self, key: str) -> int:
        return self.key_lines.get(key, self.line)


class _Problem(Exception):
    """What is wrong with the text, and on which line (None: no line to name)."""

    def __init__(self, message: str, line: int | None) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


def _refused(message: str, mark: yaml.Mark) -> _Problem:
    """Valid YAML that a launch file may not contain."""
    return _Problem(message, mark.line + 1)


class _Loader(yaml.SafeLoader):
    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        # node -> (depth, values) with aliases expanded; a node is measured once it is complete.
        self._measured: dict[Node, tuple[int, int]] = {}

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            node = super().compose_node(parent, index)
            if node not in self._measured:
                raise _refused("an alias refers to the collection it is in", mark)
            return node
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _refused(f"nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        children: list[Node] = []
        if isinstance(node, SequenceNode):
            children = node.value
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        depth = 1 + max((self._measured[c][0] for c in children), default=0)
        values = 1 + sum(self._measured[c][1] for c in children)
        if depth > MAX_DEPTH:
            raise _refused(f"aliases nest deeper than {MAX_DEPTH} levels", node.start_mark)
        if values > MAX_NODES:
            raise _refused(f"aliases expand to more than {MAX_NODES} values", node.start_mark)
        self._measured[node] = (depth, values)
        return node

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, TypeError, KeyError, IndexError, AttributeError) as e:
            # pyyaml's constructors raise these for values such as `!!int x` or `2020-13-45`.
            shown = node.value if isinstance(node, yaml.ScalarNode) else node.id
            raise _refused(f"cannot read {shown!r:.60} as {node.tag}", node.start_mark) from e

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> LineDict:
        own = {id(key) for key, _ in node.value}
        self.flatten_mapping(node)  # merged (`<<:`) pairs first: the mapping's own ones win
        result = LineDict()
        result.line = node.start_mark.line + 1
        given: set[str] = set()
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                raise _refused(
                    f"a mapping key must be a string, got {key!r:.60} (quote it)",
                    key_node.start_mark,
                )
            if id(key_node) in own:
                if key in given:
                    raise _refused(
                        f"duplicate key {key!r:.60} (first on line {result.key_lines[key]})",
                        key_node.start_mark,
                    )
                given.add(key)
            result[key] = self.construct_object(value_node, deep=True)
            result.key_lines[key] = key_node.start_mark.line + 1
        return result

    def construct_yaml_str(self, node: Node) -> str:
        value = super().construct_yaml_str(node)
        if "\0" in value:
            raise _refused("a string contains a NUL character", node.start_mark)
        if _SURROGATE.search(value):
            # `"\\ud83d\\ude00"` (JSON style) is one character; an unpaired half is none.
            try:
                value = value.encode("utf-16", "surrogatepass").decode("utf-16")
            except UnicodeDecodeError:
                raise _refused("a string contains an unpaired surrogate (\\uD800-\\uDFFF)",
                               node.start_mark) from None
        return value

    def construct_yaml_int(self, node: Node) -> int:
        # Longer than any 64-bit literal (binary, underscores): refused before int() works on it.
        value = None if len(node.value) > 100 else super().construct_yaml_int(node)
        if value is None or not -_INT64 <= value < _INT64:
            text = node.value
            if len(text) > 24:
                text = f"{text[:20]}... ({len(text)} characters)"
            raise _refused(f"integer {text} is out of the 64-bit range", node.start_mark)
        return value


_Loader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    lambda loader, node: loader.construct_mapping(node),
)
_Loader.add_constructor("tag:yaml.org,2002:str", _Loader.construct_yaml_str)
_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def _parse(text: str) -> Any:
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - SafeLoader subclass
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = None if mark is None else mark.line + 1
        raise _Problem(f"invalid YAML: {e.problem or e.context}", line) from e
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        raise _Problem(f"invalid YAML: character #x{e.character:04x} is not allowed", line) from e
    except yaml.YAMLError as e:
        raise _Problem(f"invalid YAML: {e}", None) from e


def parse_value(text: str, where: str) -> Any:
    """One value in YAML syntax (a ``--set`` value), by the same rules as a file."""
    try:
        return _parse(text)
    except _Problem as e:
        raise ConfigError(f"{where}: {e.message}") from e


def load_yaml(path: Path) -> Any:
    """Parse the file at ``path``: UTF-8 YAML of at most ``MAX_BYTES``."""
    try:
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from e
    if len(data) > MAX_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_BYTES >> 20} MiB; not a launch file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ConfigError(f"{path}:{line}: not UTF-8 text (byte 0x{data[e.start]:02x})") from e
    try:
        return _parse(text)
    except _Problem as e:
        at = "" if e.line is None else f":{e.line}"
        raise ConfigError(f"{path}{at}: {e.message}") from e
