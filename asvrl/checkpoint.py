"""Crash-safe checkpoint files: atomic replace, the previous good file kept, a checksum verified.

A checkpoint is written to a temporary file in the same folder, fsynced, and moved over the old one
with ``os.replace``; the old one is first hard-linked to ``<name>.prev<suffix>``. A SIGKILL at any
moment therefore leaves ``<name>`` loadable (the old or the new version). The file holds the
SHA-256 of the serialised payload beside it; :func:`load_checkpoint` verifies it and reads with
``torch.load(weights_only=True)`` only, so loading never executes code.
"""

from __future__ import annotations

import hashlib
import io
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

__all__ = ["CheckpointError", "save_checkpoint", "load_checkpoint", "previous_path"]

_FORMAT = "asvrl-checkpoint-1"


class CheckpointError(ValueError):
    """A checkpoint file that is missing, truncated, corrupt or of an unknown format."""


def previous_path(path: str | Path) -> Path:
    p = Path(path)
    return p.with_name(f"{p.stem}.prev{p.suffix}")


def save_checkpoint(payload: dict[str, Any], path: str | Path, keep_previous: bool = True) -> Path:
    """Writes ``payload`` (tensors and plain containers) to ``path`` atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    torch.save(payload, buf)
    data = buf.getvalue()
    blob = torch.frombuffer(bytearray(data), dtype=torch.uint8)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save({"format": _FORMAT, "sha256": hashlib.sha256(data).hexdigest(), "payload": blob}, f)
            f.flush()
            os.fsync(f.fileno())
        if keep_previous and path.exists():
            prev, link = previous_path(path), path.with_name(f".{path.name}.prevlink")
            link.unlink(missing_ok=True)
            os.link(path, link)
            os.replace(link, prev)
        os.replace(tmp, path)
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Reads and verifies a checkpoint written by :func:`save_checkpoint` (``CheckpointError`` names
    the file when it is missing, unreadable, or its checksum does not match)."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        outer = torch.load(path, weights_only=True, map_location="cpu")
    except Exception as e:  # truncated zip, wrong file type, ...
        raise CheckpointError(f"checkpoint {path} is unreadable ({type(e).__name__}: {e})") from e
    if not isinstance(outer, dict) or outer.get("format") != _FORMAT:
        raise CheckpointError(f"{path} is not an asvrl checkpoint (no {_FORMAT!r} header)")
    data = outer["payload"].numpy().tobytes()
    if hashlib.sha256(data).hexdigest() != outer["sha256"]:
        raise CheckpointError(f"checkpoint {path} is corrupt: its SHA-256 does not match the stored one")
    try:
        return torch.load(io.BytesIO(data), weights_only=True, map_location=map_location)
    except Exception as e:
        raise CheckpointError(f"checkpoint {path} payload is unreadable ({type(e).__name__}: {e})") from e
