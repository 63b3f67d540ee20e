"""Fault injection for the sweep tests (pickled by value to the Ray workers)."""

import os
import signal
from pathlib import Path


def die_once(marker: str) -> None:
    """SIGKILLs this process the first time (``marker`` does not exist yet; it then holds the pid)."""
    if not Path(marker).exists():
        Path(marker).write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
