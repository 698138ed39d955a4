"""Typed, validated, TOML-overridable parameter dataclasses.

Every tunable in the project is a dataclass field declared with :func:`param`,
which records its unit, a one-line meaning and its valid range (a number whose
range is open on a side is still held within +-DEFAULT_LIMIT, 1e6 in its unit). Sections nest:
a field whose default is a dataclass is a TOML table.

>>> @dataclass
... class Laser:
...     noise_m: float = param(0.01, "m", "half-width of the uniform range noise", lo=0.0)

This module knows nothing of the robot or the simulator; both use it.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Iterator

from pico_bt.common.errors import ConfigError

__all__ = ["param", "section", "apply_overrides", "load_toml", "describe", "dataclass"]


def param(default: Any, unit: str, doc: str, *, lo: float | None = None, hi: float | None = None,
          choices: tuple[str, ...] | None = None) -> Any:
    """A tunable: default value, unit ("m", "s", "rad", "m/s", "-", ...), meaning, valid range."""
    meta = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "choices": choices}
    if isinstance(default, (list, dict, set)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def section(cls: type) -> Any:
    """A nested section (a dataclass) with its defaults."""
    return field(default_factory=cls)


#: the bound of a number whose setting declares no minimum or maximum (either way, in its unit)
DEFAULT_LIMIT = 1e6


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters, safe for any nesting (for one-line messages)."""
    try:
        text = repr(value)
    except (RecursionError, ValueError):
        text = f"a deeply nested {type(value).__name__}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _check_number(path: str, meta: Any, value: Any, default: int | float) -> int | float:
    """``value`` as a finite number of the kind of ``default`` (an int stays an int)."""
    unit = meta.get("unit", "")
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {_short(value)}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{path}: expected a number [{unit}], got {_short(value)}")
    try:
        value = float(value)
    except OverflowError:
        raise ConfigError(f"{path}: {_short(value)} is too large for a number [{unit}]") from None
    if not math.isfinite(value):
        raise ConfigError(f"{path}: expected a finite number [{unit}], got {value}")
    return value


def _check_range(path: str, meta: Any, value: Any) -> None:
    """``value`` within the declared ``lo``/``hi`` (inclusive) and ``choices``."""
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    if _is_number(value):            # no number is unbounded: 1e308 in a sigma overflows its square
        lo = -DEFAULT_LIMIT if lo is None else lo
        hi = DEFAULT_LIMIT if hi is None else hi
    if lo is not None and value < lo:
        raise ConfigError(f"{path}: {_short(value)} is below the minimum {lo} [{meta.get('unit', '')}]")
    if hi is not None and value > hi:
        raise ConfigError(f"{path}: {_short(value)} is above the maximum {hi} [{meta.get('unit', '')}]")
    if choices is not None and value not in choices:
        raise ConfigError(f"{path}: {_short(value)} is not one of {', '.join(choices)}")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_value(path: str, f: dataclasses.Field, value: Any, default: Any) -> Any:
    """Coerce ``value`` to the type of ``default`` and check the declared range.

    Numbers must be finite (no default is infinite, so no setting takes inf).
    A list whose default holds numbers must hold as many finite numbers as the
    default (a sector is [from, to]); the range applies to each element.
    """
    meta = f.metadata
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {_short(value)}")
        return value
    if _is_number(default):
        value = _check_number(path, meta, value, default)
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {_short(value)}")
    elif isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected a list, got {_short(value)}")
        if default and all(_is_number(d) for d in default):
            if len(value) != len(default):
                raise ConfigError(f"{path}: expected a list of {len(default)} numbers "
                                  f"[{meta.get('unit', '')}], got {len(value)}: {_short(value)}")
            items = []
            for i, (v, d) in enumerate(zip(value, default)):
                item = _check_number(f"{path}[{i}]", meta, v, d)
                _check_range(f"{path}[{i}]", meta, item)
                items.append(item)
            return type(default)(items)
        return type(default)(value)
    _check_range(path, meta, value)
    return value


def apply_overrides(obj: Any, overrides: dict[str, Any], where: str = "") -> Any:
    """A copy of dataclass ``obj`` with ``overrides`` (nested dicts) applied and validated."""
    if not isinstance(overrides, dict):
        raise ConfigError(f"{where or 'config'}: expected a table of settings, got {_short(overrides)}")
    known = {f.name: f for f in fields(obj)}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        path = f"{where}.{key}" if where else key
        if key not in known:
            raise ConfigError(f"{path}: unknown setting (known: {', '.join(sorted(known))})")
        current = getattr(obj, key)
        if is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"{path}: expected a table of settings, got {_short(value)}")
            changes[key] = apply_overrides(current, value, path)
        else:
            changes[key] = _check_value(path, known[key], value, current)
    new = replace(obj, **changes)
    validate = getattr(new, "validate", None)
    if callable(validate):
        problem = validate()
        if problem:
            raise ConfigError(f"{where or 'config'}: {problem}")
    return new


#: the largest config file read [bytes]; a config is a few kilobytes, anything this big is not one
MAX_TOML_BYTES = 1_000_000


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing, special (pipe, device), oversized or malformed file is a :class:`ConfigError`."""
    p = Path(path)
    try:
        if not p.exists():
            raise ConfigError(f"{p}: no such config file")
        if not p.is_file():
            raise ConfigError(f"{p}: not a regular file")
        with p.open("rb") as fh:
            raw = fh.read(MAX_TOML_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    if len(raw) > MAX_TOML_BYTES:
        raise ConfigError(f"{p}: more than {MAX_TOML_BYTES} bytes: not a config file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte {exc.start}: {raw[exc.start:exc.start + 1]!r})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise ConfigError(f"{p}: not valid TOML (nested too deeply)") from None
    except ValueError as exc:            # Python's digit limit on integers
        raise ConfigError(f"{p}: not valid TOML ({str(exc).split(';')[0]})") from None


def describe(obj: Any, where: str = "") -> Iterator[tuple[str, Any, str, str]]:
    """Every leaf setting as (dotted path, value, unit, meaning), for docs and ``pico config``."""
    for f in fields(obj):
        path = f"{where}.{f.name}" if where else f.name
        value = getattr(obj, f.name)
        if is_dataclass(value):
            yield from describe(value, path)
        else:
            yield path, value, f.metadata.get("unit", ""), f.metadata.get("doc", "")


def check_all_documented(obj: Any) -> list[str]:
    """Paths of leaf settings declared without :func:`param` (no unit or meaning)."""
    return [p for p, _v, unit, doc in describe(obj) if not unit or not doc]

