"""YAML round-trip of (nested) configuration dataclasses, type-checked on the way in.

Every recipe saves its config beside its results and can be re-run from that file. Loading uses
``yaml.safe_load`` only, so a config file can never execute code. :func:`from_dict` checks every
value against the dataclass field's annotation: a string where a float belongs, ``'no'`` for a
bool or ``8.5`` for an int is a ``TypeError`` naming the field, never a silently wrong run.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")

__all__ = ["to_dict", "from_dict", "save_yaml", "load_yaml", "atomic_write_text"]


def to_dict(cfg: Any) -> Any:
    """Converts a (nested) dataclass into plain Python containers (tuples become lists)."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v) for v in cfg]
    if isinstance(cfg, dict):
        return {k: to_dict(v) for k, v in cfg.items()}
    return cfg


def _type_name(hint: Any) -> str:
    return getattr(hint, "__name__", None) or str(hint).replace("typing.", "")


def _coerce(hint: Any, value: Any, where: str) -> Any:
    """``value`` checked (and tuples/dataclasses built) against the annotation ``hint``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in (a for a in args if a is not type(None)):
            try:
                return _coerce(option, value, where)
            except (TypeError, ValueError, KeyError) as e:
                errors.append(str(e))
        raise TypeError(f"{where}: {value!r} matches none of {_type_name(hint)} ({'; '.join(errors)})")
    if dataclasses.is_dataclass(hint):
        if isinstance(value, hint):
            return value
        return from_dict(hint, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise TypeError(f"{where}: expected a list for {_type_name(hint)}, got {type(value).__name__} {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise TypeError(f"{where}: expected {len(args)} entries, got {len(value)}")
        return tuple(_coerce(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin is list:
        if not isinstance(value, (list, tuple)):
            raise TypeError(f"{where}: expected a list, got {type(value).__name__} {value!r}")
        return [_coerce(args[0], v, f"{where}[{i}]") for i, v in enumerate(value)] if args else list(value)
    if origin is dict:
        if not isinstance(value, dict):
            raise TypeError(f"{where}: expected a mapping, got {type(value).__name__} {value!r}")
        kt, vt = args if args else (Any, Any)
        return {_coerce(kt, k, where): _coerce(vt, v, f"{where}.{k}") for k, v in value.items()}
    if hint is bool:
        if not isinstance(value, bool):
            raise TypeError(f"{where}: expected true or false, got {type(value).__name__} {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{where}: expected an integer, got {type(value).__name__} {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint_ = ""
            if isinstance(value, str):
                try:
                    float(value)
                    hint_ = " (YAML reads an exponent without a dot as a string: write 5.0e-4, not 5e-4)"
                except ValueError:
                    pass
            raise TypeError(f"{where}: expected a number, got {type(value).__name__} {value!r}{hint_}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise TypeError(f"{where}: expected a string, got {type(value).__name__} {value!r}")
        return value
    if hint is type(None):
        if value is not None:
            raise TypeError(f"{where}: expected null, got {value!r}")
        return None
    if isinstance(hint, type) and not isinstance(value, hint):
        raise TypeError(f"{where}: expected {hint.__name__}, got {type(value).__name__} {value!r}")
    return value


def from_dict(cls: type[T], data: dict[str, Any], where: str | None = None) -> T:
    """Builds dataclass ``cls`` from ``data``, checking every value against its field's type.

    Unknown keys raise ``KeyError`` naming them; a value of the wrong type raises ``TypeError``
    naming the field (``PPOConfig.lr: expected a number, got str '5e-4x'``).
    """
    where = where or cls.__name__
    if not isinstance(data, dict):
        raise TypeError(f"{where}: expected a mapping for {cls.__name__}, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init]
    unknown = set(data) - {f.name for f in fields}
    if unknown:
        raise KeyError(f"unknown field(s) for {where}: {sorted(unknown)}")
    kwargs = {f.name: _coerce(hints[f.name], data[f.name], f"{where}.{f.name}") for f in fields if f.name in data}
    return cls(**kwargs)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temporary file, fsync and ``os.replace``: a reader (or
    a crash) sees the old file or the new one, never half of one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_yaml(cfg: Any, path: str | Path) -> None:
    """Writes ``cfg`` (a dataclass or a dict of them) as YAML, atomically."""
    atomic_write_text(path, yaml.safe_dump(to_dict(cfg), sort_keys=False))


def load_yaml(path: str | Path, cls: type[T] | None = None) -> Any:
    """Reads YAML with ``safe_load``; builds (and type-checks) ``cls`` from it when given. A file
    that is not UTF-8 text or not YAML is a ``ValueError`` naming it."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as e:
        where = f" ({str(e).splitlines()[0]})" if isinstance(e, yaml.YAMLError) else ""
        raise ValueError(f"{path} is not a YAML text file{where}") from None
    return from_dict(cls, data, f"{Path(path).name}: {cls.__name__}") if cls is not None else data
