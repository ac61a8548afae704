"""Reading a scenario file: bytes to text to YAML to plain data, and the line
of each field.

The file is read with PyYAML's safe loader only (:class:`Loader`): a tag that
would construct a Python object (``!!python/object/apply:os.system``) is
refused before anything is built, so a scenario file never runs code.  The
cost is bounded by the file, not by its expansion: at most
:data:`~kit.scenario.fields.MAX_FILE_BYTES` bytes, :data:`MAX_ALIASES` aliases
(each ``*name`` may stand for a large value), integers of at most 24 digits
(a longer one, or ``!!int abc``, becomes a :class:`~kit.scenario.values.Bad`
that the field's check reports with its path).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from kit.errors import KitError
from kit.files import read_regular
from kit.scenario.fields import MAX_ALIASES, MAX_DEPTH, MAX_FILE_BYTES
from kit.scenario.values import Bad, describe, show
from kit.scenario.values import text as text_of

_Y = "tag:yaml.org,2002:"
# YAML tags that construct plain data; anything else is refused.
_SAFE_TAGS = {_Y + t for t in "str int float bool null seq map merge value".split()}


# libyaml's loader when PyYAML was built with it (the same API, in C).
_Base: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class Loader(_Base):  # type: ignore[valid-type,misc]  # a base chosen at import
    """PyYAML's safe loader (libyaml's when there), reading floats as YAML 1.2
    does.

    PyYAML follows YAML 1.1, where ``1e-2`` is a string; this loader adds the
    YAML 1.2 float pattern (after the integer one, so ``12`` stays an
    integer).  A scalar tagged ``!!int``/``!!float``/``!!bool`` that is not
    one, or an integer of more than 24 digits, becomes a :class:`Bad` value.

    Examples
    --------
    >>> yaml.load("[1e-2, 1.0e12, -.5, 12, '1e-2']", Loader=Loader)
    [0.01, 1000000000000.0, -0.5, 12, '1e-2']
    >>> yaml.load("[!!int abc, 1%s]" % ("0" * 30), Loader=Loader)
    ['abc' tagged !!int (not one), an integer of 31 digits]
    """

    def _plain(self, node, construct, kind):
        text = self.construct_scalar(node)
        digits = len(text.lstrip("+-"))
        if kind == "int" and digits > 24 and text.lstrip("+-").isdigit():
            return Bad(f"an integer of {digits} digits")
        try:
            return construct(self, node)
        except (ValueError, KeyError, OverflowError):
            return Bad(f"{show(text)} tagged !!{kind} (not one)")


for _kind, _make in (
    ("int", yaml.SafeLoader.construct_yaml_int),
    ("float", yaml.SafeLoader.construct_yaml_float),
    ("bool", yaml.SafeLoader.construct_yaml_bool),
):
    Loader.add_constructor(
        _Y + _kind, lambda self, node, m=_make, k=_kind: self._plain(node, m, k)
    )
Loader.add_implicit_resolver(
    _Y + "float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$"),
    list("-+.0123456789"),
)


class Lines(dict[str, int]):
    """Field path -> line of a parsed file; ``quoted``: paths of quoted scalars."""

    def __init__(self) -> None:
        super().__init__()
        self.quoted: set[str] = set()


@dataclass(frozen=True)
class Kind:
    """What kind of YAML file is read, for its limits and messages."""

    #: What the messages call it: "scenario", "sweep file".
    noun: str
    #: What it must be when it is no mapping: "a scenario must be a mapping ...".
    mapping: str
    #: Largest file, bytes, and the constant that says so.
    cap: int = MAX_FILE_BYTES
    limit: str = "kit.scenario.MAX_FILE_BYTES"

    @property
    def file(self) -> str:
        """The noun with "file" (``read_regular``'s messages)."""
        return self.noun if self.noun.endswith("file") else self.noun + " file"


#: A scenario file (``kit.scenario.load``).
SCENARIO = Kind(
    "scenario", "a scenario must be a mapping of sections (name:, grid:, room:, ...)"
)


def read(
    path: str | Path, source: str, kind: Kind = SCENARIO
) -> tuple[dict[str, Any], Lines]:
    """``(data, lines)`` of the YAML file ``path`` (a scenario file, or another
    ``kind``: a sweep file); KitError if unreadable."""
    raw = read_regular(path, kind.cap, kind.file, kind.limit)
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise KitError(f"{source}: is UTF-16 text; save it as UTF-8")
    if b"\0" in raw:
        raise KitError(f"{source}: is a binary file, not a YAML {kind.noun}")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise KitError(
            f"{source}: is not UTF-8 text (byte {err.start}); is it a binary file?"
        ) from None
    return parse(text, source, kind)


def parse(
    text: str, source: str, kind: Kind = SCENARIO
) -> tuple[dict[str, Any], Lines]:
    """``(data, lines)`` of YAML ``text``; KitError listing what is wrong."""
    loader = None
    try:
        loader = Loader(text)
        node = loader.get_single_node()
        if node is None:
            raise KitError(f"{source}: is empty (no YAML document in it)")
        lines, problems = Lines(), list[str]()
        state = _Walk(kind.noun)
        _walk(node, "", lines, problems, source, state)
        if problems:
            raise Problems(source, problems)
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"{source}:{mark.line + 1}" if mark else source
        if "expected a single document" in str(err.context or ""):
            raise KitError(
                f"{where}: holds several YAML documents ('---'); "
                "a scenario file is one document"
            ) from None
        what = text_of(err.problem or err.context or "cannot be parsed")
        raise KitError(f"{where}: YAML syntax error: {what}") from None
    except yaml.reader.ReaderError as err:  # a character YAML does not allow
        line = len(text[: err.position].splitlines()) or 1
        raise KitError(
            f"{source}:{line}: YAML error: {text_of(err.reason)} "
            f"(character #x{err.character:04x})"
        ) from None
    except yaml.YAMLError as err:
        raise KitError(f"{source}: YAML error: {text_of(err)}") from None
    except RecursionError:
        raise KitError(f"{source}: is nested too deeply to be a {kind.noun}") from None
    finally:
        if loader is not None:
            loader.dispose()
    if not isinstance(data, dict):
        raise KitError(
            f"{source}:{node.start_mark.line + 1}: {kind.mapping}, got {describe(data)}"
        )
    return data, lines


class Problems(KitError):
    """Every problem of one scenario, one message each (``.problems``)."""

    def __init__(self, source: str, problems: list[str]):
        self.problems = list(problems)
        listed = "\n".join(f"  - {p}" for p in problems)
        n = len(problems)
        super().__init__(
            problems[0] if n == 1 else f"{source}: {n} problems:\n{listed}"
        )


@dataclass
class _Walk:
    """What :func:`_walk` carries through the tree."""

    noun: str
    seen: set[int] = field(default_factory=set)
    aliases: int = 0


def _walk(
    node: yaml.Node,
    path: str,
    lines: dict[str, int],
    problems: list[str],
    source: str,
    state: _Walk,
    at: int = 1,
    depth: int = 0,
) -> None:
    """Record the line of each field path (and, in :class:`Lines`, which
    values were quoted); refuse tags that build objects and trees deeper than
    :data:`MAX_DEPTH`.  Each node is walked once; each further way to it is an
    alias (``*name``), counted up to :data:`MAX_ALIASES` (``at``: the line of
    the node that holds it)."""
    if id(node) in state.seen:
        state.aliases += 1
        if state.aliases == MAX_ALIASES + 1:
            problems.append(
                f"{source}:{at}: more than {MAX_ALIASES} aliases (*name) "
                "(kit.scenario.MAX_ALIASES)"
            )
        return
    if state.aliases > MAX_ALIASES:
        return
    state.seen.add(id(node))
    line = node.start_mark.line + 1
    if depth > MAX_DEPTH:
        raise KitError(f"{source}:{line}: is nested too deeply to be a {state.noun}")
    if node.tag not in _SAFE_TAGS:
        tag = "!!" + node.tag[len(_Y) :] if node.tag.startswith(_Y) else node.tag
        problems.append(
            f"{source}:{line}: {path or 'the document'}: YAML tag "
            f"{show(tag)} is not allowed: a {state.noun} holds plain data only "
            "(numbers, strings, lists, mappings); nothing was run"
        )
    elif isinstance(node, yaml.ScalarNode):
        if node.style in ("'", '"') and isinstance(lines, Lines):
            lines.quoted.add(path)
    elif isinstance(node, yaml.MappingNode):
        keys = set()
        for key, value in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else "?"
            sub = f"{path}.{name}" if path else str(name)
            if key.tag == _Y + "merge":
                _walk(value, path, lines, problems, source, state, line, depth)
                continue
            if name in keys:
                problems.append(
                    f"{source}:{key.start_mark.line + 1}: {show(sub)[1:-1]}: duplicate "
                    "key (YAML would silently keep only the last one)"
                )
            keys.add(name)
            lines.setdefault(sub, key.start_mark.line + 1)
            _walk(key, sub, {}, problems, source, state, line, depth + 1)
            _walk(value, sub, lines, problems, source, state, line, depth + 1)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            sub = f"{path}[{i}]"
            lines.setdefault(sub, item.start_mark.line + 1)
            _walk(item, sub, lines, problems, source, state, line, depth + 1)
