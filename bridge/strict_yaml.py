"""A strict PyYAML safe loader for configuration files.

PyYAML's `safe_load` takes the last of two equal keys, recurses once per nesting level
(a 50,000-deep `[[[...]]]` ends in RecursionError) and follows YAML 1.1, where `1e-05`
is a string. Configuration files are small, flat and written by hand, so this loader
rejects duplicate keys (naming the dotted key and its line), stops at `MAX_DEPTH` levels
before composing deeper, and reads the YAML 1.2 / JSON float forms (`1e-05`, `1E+16`) as
numbers, so that a scenario written by a JSON encoder reads back as the same values.
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import Resolver
from yaml.scanner import Scanner

MAX_DEPTH = 32  # nesting levels of mappings and lists; scenario files need 4


class YamlInputError(ValueError):
    """A structural problem of the file (not of YAML syntax): duplicate key, too deep."""

    def __init__(self, message: str, line: int | None) -> None:
        super().__init__(message)
        self.line = line


if yaml.__with_libyaml__:  # libyaml parses 5x faster; the composing stays in Python, bounded
    from yaml.cyaml import CParser as _EventSource
else:

    class _EventSource(Reader, Scanner, Parser):  # type: ignore[no-redef]
        def __init__(self, stream: Any) -> None:
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            Parser.__init__(self)


class StrictLoader(Composer, _EventSource, SafeConstructor, Resolver):
    """A safe loader with a depth bound, duplicate-key rejection and YAML 1.2 floats."""

    def __init__(self, stream: Any) -> None:
        _EventSource.__init__(self, stream)
        Composer.__init__(self)
        SafeConstructor.__init__(self)
        Resolver.__init__(self)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise YamlInputError(f"nested deeper than {MAX_DEPTH} levels", mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


# YAML 1.2 core schema floats without a dot (`1e-05`, `-2E+16`), which YAML 1.1 misses.
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9]+(?:\.[0-9]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


MAX_NODES = 20_000  # values in the document with every alias expanded


class _Walk:
    """One pass over the composed graph: duplicate keys, cycles, and the size and depth the
    data has once aliases are expanded (an alias "bomb" is small text but huge data)."""

    def __init__(self) -> None:
        self.measured: dict[int, tuple[int, int]] = {}  # id(node) -> (depth, nodes)
        self.open: set[int] = set()

    def measure(self, node: yaml.Node, path: str, level: int = 1) -> tuple[int, int]:
        """(height, values) of the subtree at `node`, which sits `level` levels deep."""
        line = node.start_mark.line + 1
        if level > MAX_DEPTH:
            raise YamlInputError(f"{path or 'top level'}: nested deeper than {MAX_DEPTH}", line)
        known = self.measured.get(id(node))
        if known is None:
            if id(node) in self.open:
                raise YamlInputError(
                    f"{path or 'top level'}: refers to itself (an alias cycle)", line
                )
            self.open.add(id(node))
            height, count = 0, 1
            for name, child in self._children(node, path):
                h, n = self.measure(child, name, level + 1)
                height, count = max(height, h), count + n
            self.open.discard(id(node))
            known = self.measured[id(node)] = (height + 1, count)
        if level - 1 + known[0] > MAX_DEPTH:
            raise YamlInputError(f"{path or 'top level'}: nested deeper than {MAX_DEPTH}", line)
        if known[1] > MAX_NODES:
            raise YamlInputError(
                f"{path or 'top level'}: more than {MAX_NODES} values, aliases expanded", line
            )
        return known

    @staticmethod
    def _children(node: yaml.Node, path: str) -> list[tuple[str, yaml.Node]]:
        if isinstance(node, yaml.SequenceNode):
            return [(f"{path}[{i}]", item) for i, item in enumerate(node.value)]
        if not isinstance(node, yaml.MappingNode):
            return []
        seen: set[tuple[str, str]] = set()
        out = []
        for key, value in node.value:
            name = path
            if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                name = f"{path}.{key.value}" if path else str(key.value)
                if (key.tag, key.value) in seen:
                    raise YamlInputError(f"{name}: duplicate key", key.start_mark.line + 1)
                seen.add((key.tag, key.value))
            out += [(name, key), (name, value)]
        return out


def load(text: str) -> Any:
    """The data of one YAML document; raises `yaml.YAMLError` or `YamlInputError`."""
    loader = StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _Walk().measure(node, "")
        return loader.construct_document(node)
    finally:
        loader.dispose()
