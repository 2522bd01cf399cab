"""Typed, validated configuration: frozen dataclasses built from plain (YAML) data.

Every problem is reported with its key path (``presets.quickstart.racks.rows``), and all
problems of one document are reported together, before anything is written.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Iterator, Mapping

from labels import is_finite_number
from warehouse_gen.errors import ConfigError, join_key


class Config:
    """Base of all config dataclasses: subclasses yield ``(field, message)`` from ``_problems``.

    A subclass may map keys it no longer takes to a message naming the replacement in a class
    attribute ``RENAMED`` (``{"old_key": "replaced by new_key (...)"}``).
    """

    def __post_init__(self):
        problems = list(self._problems())
        if problems:
            raise ConfigError(problems)

    def _problems(self) -> Iterator[tuple[str, str]]:
        return iter(())

    def to_dict(self) -> dict:
        """Plain data (JSON / YAML safe) with every field resolved (a nested config as its own
        ``to_dict`` gives it, so a section that leaves out unused keys does so anywhere)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _plain(value):
    if isinstance(value, Config):
        return value.to_dict()
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _convert(tp, value, key: str, problems: list, base=None):
    """Convert ``value`` to type ``tp``; on failure append a problem and return a sentinel.

    ``base`` is the field's default; a nested config given partially keeps the rest of it.
    """
    _budget["left"] -= 1
    if _budget["left"] < 0:
        raise _TooBig
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if isinstance(tp, type) and issubclass(tp, Config):
        return _from_dict(tp, value, key, problems, base)
    if tp is bool:
        if isinstance(value, bool):
            return value
        problems.append((key, f"expected true or false, got {_describe(value)}"))
        return _BAD
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        problems.append((key, f"expected an integer, got {_describe(value)}"))
        return _BAD
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not is_finite_number(value):
                problems.append((key, f"expected a finite number, got {_describe(value)}"))
                return _BAD
            return float(value)
        problems.append((key, f"expected a number, got {_describe(value)}"))
        return _BAD
    if tp is str:
        if isinstance(value, str):
            return value
        problems.append((key, f"expected a string, got {_describe(value)}"))
        return _BAD
    if origin is typing.Literal:
        if isinstance(value, str) and value in args:
            return value
        choices = ", ".join(repr(a) for a in args)
        problems.append((key, f"expected one of {choices}, got {_describe(value)}"))
        return _BAD
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            problems.append((key, f"expected a list, got {_describe(value)}"))
            return _BAD
        if len(args) == 2 and args[1] is Ellipsis:
            item_types = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                problems.append((key, f"expected a list of {len(args)} items, got {len(value)}"))
                return _BAD
            item_types = list(args)
        out = [
            _convert(t, v, f"{key}[{i}]", problems)
            for i, (t, v) in enumerate(zip(item_types, value))
        ]
        return _BAD if any(o is _BAD for o in out) else tuple(out)
    if origin is dict:
        if not isinstance(value, Mapping):
            problems.append((key, f"expected a mapping, got {_describe(value)}"))
            return _BAD
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                problems.append((key, f"keys must be strings, got {_describe(k)}"))
                return _BAD
            out[k] = _convert(args[1], v, join_key(key, k), problems)
        return _BAD if any(o is _BAD for o in out.values()) else out
    if origin in (typing.Union, types.UnionType) and all(
        isinstance(a, type) and issubclass(a, Config) for a in args
    ):
        # A tagged union of configs: pick the member by its ``kind`` (default: the first).
        kinds = {_field_default(_fields(a)["kind"]): a for a in args}
        kind = (
            value.get("kind", next(iter(kinds)))
            if isinstance(value, Mapping)
            else next(iter(kinds))
        )
        if not isinstance(kind, str) or kind not in kinds:
            choices = ", ".join(map(repr, kinds))
            problems.append(
                (join_key(key, "kind"), f"expected one of {choices}, got {_describe(kind)}")
            )
            return _BAD
        member = kinds[kind]
        return _from_dict(member, value, key, problems, base if isinstance(base, member) else None)
    if origin in (typing.Union, types.UnionType) and type(None) in args:
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)][0]
        return _convert(inner, value, key, problems)
    raise TypeError(f"unsupported config type {tp!r} at {key}")  # a bug in whgen, not in input


class _Bad:
    def __repr__(self):
        return "<invalid>"


_BAD = _Bad()


def from_dict(cls, data, key: str = ""):
    """Build config dataclass ``cls`` from ``data`` (a mapping; missing keys take defaults,
    also inside nested configs given in part).

    Raises :class:`ConfigError` listing every problem, each with its key path under ``key``.
    """
    problems: list = []
    _budget["left"] = MAX_NODES
    try:
        result = _from_dict(cls, data, key, problems)
    except (RecursionError, _TooBig):
        raise ConfigError(
            [(key, f"is nested too deeply or too large (more than {MAX_NODES} values)")]
        ) from None
    if problems:
        raise ConfigError(problems)
    return result


#: Most values one config document may hold (YAML aliases can make small files enormous).
MAX_NODES = 100_000
_budget = {"left": MAX_NODES}


class _TooBig(Exception):
    pass


def _fields(cls) -> dict:
    return {f.name: f for f in dataclasses.fields(cls)}


def _field_default(f):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def _from_dict(cls, data, key, problems, base=None):
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        problems.append((key, f"expected a mapping of settings, got {_describe(data)}"))
        return _BAD
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    names = list(fields)
    renamed = getattr(cls, "RENAMED", {})
    for k in data:
        if k in renamed:
            problems.append((join_key(key, str(k)), renamed[k]))
        elif k not in fields:
            shown = k if isinstance(k, str) else _describe(k)
            problems.append(
                (join_key(key, str(shown)), f"unknown key (expected one of: {', '.join(names)})")
            )
    kwargs, bad = {}, set()
    for name, f in fields.items():
        default = getattr(base, name) if base is not None else _field_default(f)
        if name in data:
            value = _convert(hints[name], data[name], join_key(key, name), problems, default)
            if value is _BAD:
                bad.add(name)
                value = default
            kwargs[name] = value
        else:
            kwargs[name] = default
    if bad:
        # Still report range problems of the fields that did convert, from a partial instance.
        partial = object.__new__(cls)
        for name, value in kwargs.items():
            object.__setattr__(partial, name, value)
        try:
            extra = [
                (k, m) for k, m in partial._problems() if k.split(".")[0].split("[")[0] not in bad
            ]
        except (TypeError, ValueError, AttributeError):
            extra = []
        problems.extend((join_key(key, k), m) for k, m in extra)
        return _BAD
    try:
        return cls(**kwargs)
    except ConfigError as err:
        problems.extend(err.prefixed(key).problems)
        return _BAD
