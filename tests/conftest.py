"""Shared test set-up: one torch thread per test process, recipes run in process, and session
fixtures (one tiny trained run, its ``policy.pt`` and its bundle) for every test that needs a
trained policy but not a particular one."""

from __future__ import annotations

import io
import os
import runpy
import sys
import traceback
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import pytest

# before torch is imported anywhere: subprocesses started by tests inherit one thread too
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import torch  # noqa: E402

RECIPES = Path(__file__).resolve().parents[1] / "recipes"


def pytest_configure(config) -> None:
    torch.set_num_threads(1)


def pytest_collection_modifyitems(config, items) -> None:
    """The ``slow`` tests first (a stable sort): with two xdist workers a long test that started
    last would leave the other worker idle until it ends."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """A recipe run in process may set its own thread count; the next test gets one again."""
    yield
    if torch.get_num_threads() != 1:
        torch.set_num_threads(1)


@dataclass
class RecipeRun:
    """What a recipe run gave: its exit status and what it printed (as ``subprocess.run`` would)."""

    returncode: int
    stdout: str
    stderr: str


def run_recipe(script: str, *args: str, cwd) -> RecipeRun:
    """Runs ``recipes/<script>`` in this process as ``python recipes/<script> args...`` would,
    from ``cwd`` (``runpy`` with ``sys.argv``): the same argparse, the same exit status, the same
    output, without a new interpreter's 4-9 s of ``import torch``."""
    path = RECIPES / script
    out, err = io.StringIO(), io.StringIO()
    old_argv, old_cwd, old_path = sys.argv, os.getcwd(), list(sys.path)
    sys.argv = [str(path), *map(str, args)]
    sys.path.insert(0, str(RECIPES))  # as the interpreter does for the script's folder
    os.chdir(cwd)
    code = 0
    try:
        with redirect_stdout(out), redirect_stderr(err):
            runpy.run_path(str(path), run_name="__main__")
    except SystemExit as e:
        if e.code is None or isinstance(e.code, int):
            code = e.code or 0
        else:  # sys.exit("message"): printed to stderr, status 1
            err.write(f"{e.code}\n")
            code = 1
    except Exception:  # an uncaught exception: the traceback on stderr, status 1
        err.write(traceback.format_exc())
        code = 1
    finally:
        sys.argv, sys.path[:] = old_argv, old_path
        os.chdir(old_cwd)
    return RecipeRun(code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def heading_bundle_dir(tmp_path_factory) -> Path:
    """One deployment bundle of the scripted :class:`HeadingController` (a stand-in for a trained
    ``policy.pt``) for every test that needs a bundle but not a particular policy (runtime, HIL).
    Read-only: a test that changes a bundle makes its own."""
    from asvrl.deploy import export_bundle
    from asvrl.testing.controllers import HeadingController

    return Path(export_bundle(torch.jit.script(HeadingController()), tmp_path_factory.mktemp("session") / "bundle"))
