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
    v = float(value)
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


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (a typo must not pass silently)."""


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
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


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path, err=NhplanError) -> Any:
    """Read a YAML file; a missing file or a syntax error becomes one clear line."""
    import os
    p = os.fspath(path)
    try:
        with open(p, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise err("no such file", file=p) from None
    except IsADirectoryError:
        raise err("is a directory, not a file", file=p) from None
    except OSError as e:
        raise err(f"cannot read: {e.strerror}", file=p) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise err("not a text (UTF-8) file", file=p) from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = (e.problem or e.context or "syntax error").strip()
        raise err(f"YAML syntax error: {problem}", file=p, entry=where) from None
    except yaml.YAMLError as e:  # pragma: no cover - other YAML errors
        raise err(f"YAML error: {e}", file=p) from None
