"""YAML with line numbers: the reader of robot and study files, so that every message can name
the line of the key it is about.

``load_yaml`` reads YAML text with PyYAML's safe loader into plain containers that remember
where their keys and items are (``LineMap``, ``LineSeq``) and how their scalars were written
(``1`` or ``on`` as a point name); it refuses nesting deeper than MAX_DEPTH and an alias
inside itself with a RobotFileError instead of a RecursionError.
"""

from __future__ import annotations

from typing import Any

import yaml

from ..errors import RobotFileError
from .limits import MAX_DEPTH

__all__ = ["LineMap", "LineSeq", "load_yaml"]


class LineMap(dict):
    """A mapping that remembers the line of each key (1-based) and the text of its scalar values."""

    line: int | None = None
    lines: dict[str, int]
    texts: dict[str, str]


class LineSeq(list):
    """A sequence that remembers the line of each item (1-based) and the text of its scalars."""

    line: int | None = None
    lines: list[int]
    texts: list[str | None]  # a scalar item as written (``1`` or ``on`` as a point name), else None


def load_yaml(text: str, path: str) -> Any:
    """The YAML text as LineMap, LineSeq and scalars; RobotFileError naming ``path`` (and the
    line, where YAML knows it) for text that is not YAML, empty or nested too deeply."""
    try:
        loader = yaml.SafeLoader(text)
    except yaml.YAMLError as exc:  # the reader checks the characters at once (e.g. a NUL)
        raise RobotFileError(path, None, f"YAML error: {' '.join(str(exc).split())}") from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise RobotFileError(path, None, "file is empty")
        return _construct(loader, node, path, "", {}, set(), 0)
    except RecursionError:  # PyYAML composes nodes recursively
        raise RobotFileError(
            path, None, f"YAML nested too deeply (a robot file needs at most {MAX_DEPTH} levels)"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = (exc.problem or exc.context or "invalid YAML").strip()
        raise RobotFileError(path, None, f"YAML syntax error: {problem}", mark.line + 1 if mark else None) from None
    except yaml.YAMLError as exc:
        raise RobotFileError(path, None, f"YAML error: {' '.join(str(exc).split())}") from None
    finally:
        loader.dispose()


def _key_text(loader: yaml.SafeLoader, node: yaml.Node, path: str = "<robot>", key: str = "") -> str:
    # A key as written: ``1:`` or ``on:`` name points "1" and "on", not 1 and True.
    if isinstance(node, yaml.ScalarNode):
        return node.value
    return str(_value(loader, node, path, key, node.start_mark.line + 1))


def _value(loader: yaml.SafeLoader, node: yaml.Node, path: str, key: str, line: int) -> Any:
    """A scalar as YAML reads it; RobotFileError for one Python refuses to make: an integer of
    more digits than ``int`` converts (``sys.get_int_max_str_digits``), a date that does not
    exist (``2024-02-30``)."""
    try:
        return loader.construct_object(node, deep=True)
    except (ValueError, OverflowError) as exc:
        text = str(getattr(node, "value", ""))
        digits = sum(c.isdigit() for c in text)
        if "digits" in str(exc) and digits:
            why = f"an integer of {digits} digits is too large"
        else:
            shown = text if len(text) <= 40 else text[:37] + "..."
            why = f"cannot read {shown!r}: {exc}"
        raise RobotFileError(path, key or None, why, line) from None


def _construct(loader: yaml.SafeLoader, node: yaml.Node, path: str, key: str, done: dict, busy: set, depth: int) -> Any:
    """Plain containers with line numbers; ``key`` is the dotted path of ``node`` for messages.

    ``done`` shares the value of a node reached again through an alias (so aliases cost no
    more than their text); ``busy`` holds the nodes being built, an alias inside itself.
    """
    line = node.start_mark.line + 1
    if depth > MAX_DEPTH:
        raise RobotFileError(path, key or None, f"nested more than {MAX_DEPTH} levels deep", line)
    if id(node) in done:
        return done[id(node)]
    if id(node) in busy:
        raise RobotFileError(path, key or None, "a YAML alias refers to itself", line)
    busy.add(id(node))
    try:
        if isinstance(node, yaml.MappingNode):
            out: Any = LineMap()
            out.line, out.lines, out.texts = line, {}, {}
            for key_node, value_node in node.value:
                name = _key_text(loader, key_node, path, key)
                where = f"{key}.{name}" if key else name
                if name in out:
                    raise RobotFileError(path, where, "duplicate key", key_node.start_mark.line + 1)
                out[name] = _construct(loader, value_node, path, where, done, busy, depth + 1)
                out.lines[name] = key_node.start_mark.line + 1
                if isinstance(value_node, yaml.ScalarNode):
                    out.texts[name] = value_node.value
        elif isinstance(node, yaml.SequenceNode):
            out = LineSeq(
                _construct(loader, item, path, f"{key}[{i}]", done, busy, depth + 1)
                for i, item in enumerate(node.value)
            )
            out.line, out.lines = line, [item.start_mark.line + 1 for item in node.value]
            out.texts = [item.value if isinstance(item, yaml.ScalarNode) else None for item in node.value]
        else:
            out = _value(loader, node, path, key, line)
    finally:
        busy.discard(id(node))
    done[id(node)] = out
    return out
