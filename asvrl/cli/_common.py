"""The flag vocabulary every command shares, and the start of a command's heavy part."""

from __future__ import annotations

import argparse
import math


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def nonneg_int(text: str) -> int:
    v = _int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text}")
    return v


def positive_int(text: str) -> int:
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return v


def finite_float(text: str) -> float:
    """A finite number (NaN and infinities refused: they would run, silently, as nonsense)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return v


def positive_float(text: str) -> float:
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return v


def bounded_float(lo: float, hi: float):
    """A finite number in [lo, hi]."""

    def parse(text: str) -> float:
        v = finite_float(text)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected a number in [{lo:g}, {hi:g}], got {text}")
        return v

    return parse


#: what a command's input error is (a file that is missing, unreadable or of the wrong kind, a value
#: out of range): one line naming it and exit status 2, never a traceback (ASVRL_TRACEBACK=1 shows it)
INPUT_ERRORS: tuple[type[BaseException], ...] = (ValueError, OSError, EOFError)


def input_error_line(e: BaseException) -> str:
    """One line for an input error: the exception's message, its first line, with its kind when it says little."""
    text = (str(e).strip().splitlines() or [""])[0]
    if not text or not isinstance(e, (ValueError, OSError)):
        return f"{type(e).__name__}: {text or 'no detail'}"
    if isinstance(e, OSError) and e.filename and str(e.filename) not in text:
        return f"{text}: {e.filename}"
    return text


def run_command(run, args: argparse.Namespace, ap: argparse.ArgumentParser):
    """``run(args, ap)`` with every input error (:data:`INPUT_ERRORS`, and a YAML, zip or pickle
    error from a user's file) as one line on stderr and exit status 2."""
    import os
    import pickle
    import zipfile

    import yaml

    try:
        return run(args, ap)
    except (*INPUT_ERRORS, yaml.YAMLError, zipfile.BadZipFile, pickle.UnpicklingError) as e:
        if os.environ.get("ASVRL_TRACEBACK"):
            raise
        ap.exit(2, f"{ap.prog}: error: {input_error_line(e)}\n")


def add_out(ap: argparse.ArgumentParser, default: str) -> None:
    ap.add_argument("--out", default=default, help=f"output folder (default {default})")


def add_seed(ap: argparse.ArgumentParser, default: int = 0, what: str = "") -> None:
    ap.add_argument("--seed", type=nonneg_int, default=default, help=f"the seed{what} (default {default})")


def add_seeds(ap: argparse.ArgumentParser, default: list[int] | None, what: str) -> None:
    ap.add_argument("--seeds", type=nonneg_int, nargs="+", default=default, metavar="SEED", help=what)


def add_threads(ap: argparse.ArgumentParser, default: int | None = None) -> None:
    ap.add_argument("--threads", type=positive_int, default=default,
                    help="torch CPU threads (default: torch's; give concurrent jobs 1 each)")  # fmt: skip


def add_device(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--device", default=None, help="torch device, e.g. cpu or cuda (default: cpu)")


def add_progress(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")


def start(args: argparse.Namespace) -> None:
    """The heavy part begins: torch's thread count from ``--threads`` (when the command has it)."""
    threads = getattr(args, "threads", None)
    if threads:
        import torch

        torch.set_num_threads(int(threads))
