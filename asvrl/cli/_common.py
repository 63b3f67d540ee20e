"""The flag vocabulary every command shares, and the start of a command's heavy part."""

from __future__ import annotations

import argparse


def nonneg_int(text: str) -> int:
    v = int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text}")
    return v


def positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return v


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
