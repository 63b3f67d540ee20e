"""YAML round-trip of (nested) configuration dataclasses.

Every recipe saves its config beside its results and can be re-run from that file. Loading uses
``yaml.safe_load`` only, so a config file can never execute code.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")

__all__ = ["to_dict", "from_dict", "save_yaml", "load_yaml"]


def to_dict(cfg: Any) -> Any:
    """Converts a (nested) dataclass into plain Python containers (tuples become lists)."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v) for v in cfg]
    if isinstance(cfg, dict):
        return {k: to_dict(v) for k, v in cfg.items()}
    return cfg


def from_dict(cls: type[T], data: dict[str, Any]) -> T:
    """Builds dataclass ``cls`` from ``data``; unknown keys raise ``KeyError`` naming them."""
    if not isinstance(data, dict):
        raise TypeError(f"expected a mapping for {cls.__name__}, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise KeyError(f"unknown field(s) for {cls.__name__}: {sorted(unknown)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue
        value = data[f.name]
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint) and isinstance(value, dict):
            value = from_dict(hint, value)
        elif typing.get_origin(hint) is tuple and isinstance(value, list):
            value = tuple(value)
        kwargs[f.name] = value
    return cls(**kwargs)


def save_yaml(cfg: Any, path: str | Path) -> None:
    """Writes ``cfg`` (a dataclass or a dict of them) as YAML."""
    Path(path).write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))


def load_yaml(path: str | Path, cls: type[T] | None = None) -> Any:
    """Reads YAML with ``safe_load``; builds ``cls`` from it when given."""
    data = yaml.safe_load(Path(path).read_text())
    return from_dict(cls, data) if cls is not None else data
