"""Small validators shared by the map and vehicle loaders.

Each raises :class:`~nhplan.errors.NhplanError` subclasses with the entry path,
so that a bad file gets one line that says where and what.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import yaml

from nhplan.errors import NhplanError


def number(value: Any, entry: str, err=NhplanError) -> float:
    """A finite real number (bools and strings are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(f"expected a number, got {value!r}", entry=entry)
    try:
        v = float(value)
    except OverflowError:
        raise err(f"number too large: {str(value)[:20]}...", entry=entry) from None
    if not math.isfinite(v):
        raise err(f"expected a finite number, got {value!r}", entry=entry)
    return v


def positive(value: Any, entry: str, err=NhplanError) -> float:
    v = number(value, entry, err)
    if v <= 0:
        raise err(f"must be positive, got {v:g}", entry=entry)
    return v


def non_negative(value: Any, entry: str, err=NhplanError) -> float:
    v = number(value, entry, err)
    if v < 0:
        raise err(f"must not be negative, got {v:g}", entry=entry)
    return v


def numbers(value: Any, entry: str, n: int | None = None, err=NhplanError,
            what: str = "list of numbers") -> list[float]:
    """A list of finite numbers, optionally of exact length ``n``."""
    if not isinstance(value, (list, tuple)):
        raise err(f"expected a {what}, got {value!r}", entry=entry)
    if n is not None and len(value) != n:
        raise err(f"expected {n} numbers, got {len(value)}", entry=entry)
    return [number(v, f"{entry}[{i}]", err) for i, v in enumerate(value)]


def mapping(value: Any, entry: str, allowed: Iterable[str], required: Iterable[str] = (),
            err=NhplanError) -> dict:
    """A mapping whose keys are all in ``allowed`` and include ``required``."""
    if not isinstance(value, dict):
        raise err(f"expected a mapping, got {type(value).__name__}", entry=entry or None)
    allowed = list(allowed)
    for k in value:
        if k not in allowed:
            hint = _closest(str(k), allowed)
            raise err(f"unknown key {k!r}" + (f" (did you mean {hint!r}?)" if hint else "")
                      + f"; allowed: {', '.join(allowed)}", entry=entry or None)
    for k in required:
        if k not in value:
            raise err(f"missing required key {k!r}", entry=entry or None)
    return value


def _closest(word: str, choices: list[str]) -> str | None:
    import difflib
    m = difflib.get_close_matches(word, choices, n=1, cutoff=0.7)
    return m[0] if m else None


#: the largest input file read (bytes)
MAX_FILE_BYTES = 64 * 2 ** 20
#: the deepest nesting of a YAML document
MAX_YAML_DEPTH = 64


def read_bytes(path, err=NhplanError, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``; anything else is one clear line.

    Named pipes, devices and directories are refused before they are opened (reading a pipe or
    ``/dev/zero`` would block or never end).
    """
    import os
    import stat
    p = os.fspath(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise err("no such file", file=p) from None
    except OSError as e:
        raise err(f"cannot read: {e.strerror}", file=p) from None
    if stat.S_ISDIR(st.st_mode):
        raise err("is a directory, not a file", file=p)
    if not stat.S_ISREG(st.st_mode):
        raise err("not a regular file (a pipe, device or socket)", file=p)
    if st.st_size > max_bytes:
        raise err(f"file too large: {st.st_size / 2 ** 20:.1f} MB (the limit is {max_bytes / 2 ** 20:.0f} MB)",
                  file=p)
    try:
        with open(p, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise err(f"cannot read: {e.strerror}", file=p) from None
    if len(data) > max_bytes:
        raise err(f"file too large (the limit is {max_bytes / 2 ** 20:.0f} MB)", file=p)
    return data


def read_text(path, err=NhplanError, max_bytes: int = MAX_FILE_BYTES) -> str:
    """A regular UTF-8 text file (a byte-order mark is dropped)."""
    import os
    raw = read_bytes(path, err, max_bytes)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise err(f"not a text (UTF-8) file: byte {e.start} is 0x{raw[e.start]:02x}", file=os.fspath(path)) from None
    return text[1:] if text.startswith("\ufeff") else text


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (a typo must not pass silently), merge keys and huge
    integers, and reads ``1e-9`` and ``1e6`` as numbers (YAML 1.2 does, 1.1 does not); aliases and
    deep nesting are refused before it runs (:func:`_check_events`)."""


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            raise yaml.constructor.ConstructorError(None, None, "YAML merge keys (<<) are not accepted",
                                                    key_node.start_mark)
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value, not {type(key).__name__}",
                key_node.start_mark) from None
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


def _construct_int(loader, node):
    text = loader.construct_scalar(node)
    if len(text.replace("_", "").lstrip("+-")) > 300:
        raise yaml.constructor.ConstructorError(None, None, "number too large", node.start_mark)
    return yaml.SafeLoader.construct_yaml_int(loader, node)


def _configure(loader_cls):
    """The constructors and resolvers both loaders share: no duplicate keys or merge keys, no
    huge integers, and YAML 1.2 floats such as 1e-9, 1E6, -2.5e+3 (YAML 1.1 wants a dot: 1.0e-9)."""
    import re
    loader_cls.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
    loader_cls.add_constructor("tag:yaml.org,2002:int", _construct_int)
    loader_cls.add_implicit_resolver("tag:yaml.org,2002:float",
                                     re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                                     list("-+0123456789"))


_configure(_UniqueKeyLoader)


#: the largest YAML file read (bytes): YAML is parsed at ~0.3 MB/s, so larger worlds belong in grid maps
MAX_YAML_BYTES = 2 * 2 ** 20

_CLoader = getattr(yaml, "CSafeLoader", None)
if _CLoader is not None:
    class _FastUniqueKeyLoader(_CLoader):
        """libyaml's parser with the same constructors and resolvers as :class:`_UniqueKeyLoader`
        (aliases and depth are checked on the event stream first: the C composer recurses)."""

    _configure(_FastUniqueKeyLoader)


def _check_events(text: str) -> None:
    """Refuse aliases (an alias "bomb" of a few lines expands to gigabytes once walked) and nesting
    deeper than :data:`MAX_YAML_DEPTH` (the composers recurse), streaming the parser's events:
    no recursion, nothing built."""
    depth = 0
    for ev in yaml.parse(text, Loader=_CLoader or yaml.SafeLoader):
        if isinstance(ev, yaml.AliasEvent):
            raise yaml.composer.ComposerError(None, None, f"YAML aliases (*{ev.anchor}) are not accepted",
                                              ev.start_mark)
        if isinstance(ev, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                                  ev.start_mark)
        elif isinstance(ev, yaml.CollectionEndEvent):
            depth -= 1


def _load(text: str):
    _check_events(text)
    return yaml.load(text, Loader=_UniqueKeyLoader if _CLoader is None else _FastUniqueKeyLoader)


def read_yaml(path, err=NhplanError) -> Any:
    """Read a YAML file; a missing file, a syntax error or a refused construct becomes one clear line."""
    import os
    p = os.fspath(path)
    raw = read_bytes(p, err, MAX_FILE_BYTES)
    if len(raw) > MAX_YAML_BYTES:
        raise err(f"YAML file of {len(raw) / 2 ** 20:.1f} MB; nhplan reads YAML up to {MAX_YAML_BYTES / 2 ** 20:.0f} MB "
                  "(larger worlds: a grid map, ROS or MovingAI)", file=p)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise err("not a text (UTF-8) file", file=p) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        return _load(text)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = (e.problem or e.context or "syntax error").strip()
        kind = "YAML syntax error" if isinstance(e, (yaml.scanner.ScannerError, yaml.parser.ParserError)) \
            else "YAML error"
        raise err(f"{kind}: {problem}", file=p, entry=where) from None
    except RecursionError:
        raise err(f"YAML nested deeper than {MAX_YAML_DEPTH} levels", file=p) from None
    except yaml.YAMLError as e:  # pragma: no cover - other YAML errors
        raise err(f"YAML error: {' '.join(str(e).split())}", file=p) from None
