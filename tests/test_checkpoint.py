"""Crash-safe checkpoints: a SIGKILL during the write leaves a loadable file; corruption is named."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
import torch

from asvrl.checkpoint import CheckpointError, load_checkpoint, previous_path, save_checkpoint

WRITER = textwrap.dedent(
    """
    import sys, torch
    from asvrl.checkpoint import save_checkpoint
    path = sys.argv[1]
    big = torch.randn(16_000_000)  # a 64 MB "network": each save takes a while
    save_checkpoint({"version": 0, "w": big}, path)
    print("ready", flush=True)
    v = 1
    while True:
        save_checkpoint({"version": v, "w": big + v}, path)
        v += 1
    """
)


@pytest.mark.parametrize("delay", [0.05, 0.3])
def test_sigkill_during_the_save_leaves_a_loadable_checkpoint(tmp_path, delay):
    path = tmp_path / "checkpoint.pt"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(delay)  # somewhere inside a later save
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    ck = load_checkpoint(path)
    base = ck["w"] - ck["version"]
    if previous_path(path).exists():
        prev = load_checkpoint(previous_path(path))
        # killed between keeping the previous file and swapping the new one in, both are the same
        # (the save's one window): never newer than the checkpoint, never lost
        assert prev["version"] <= ck["version"]
        torch.testing.assert_close(prev["w"] - prev["version"], base)
    # no temporary file is mistaken for a checkpoint; at most the interrupted one is left over
    assert {p.name for p in tmp_path.iterdir() if not p.name.startswith(".")} <= {"checkpoint.pt", "checkpoint.prev.pt"}


def test_corrupt_and_foreign_files_are_clear_errors_naming_the_file(tmp_path):
    path = save_checkpoint({"a": torch.arange(1000)}, tmp_path / "ck.pt")
    assert load_checkpoint(path)["a"].sum() == 499500
    raw = bytearray(path.read_bytes())
    i = raw.find(torch.arange(1000).numpy().tobytes()[8:16])  # inside the payload
    raw[i] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match=r"ck\.pt is corrupt"):
        load_checkpoint(path)
    path.write_bytes(bytes(raw[: len(raw) // 2]))
    with pytest.raises(CheckpointError, match=r"ck\.pt is unreadable"):
        load_checkpoint(path)
    torch.save({"a": 1}, tmp_path / "plain.pt")
    with pytest.raises(CheckpointError, match="not an asvrl checkpoint"):
        load_checkpoint(tmp_path / "plain.pt")
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.pt")


def test_previous_checkpoint_is_kept(tmp_path):
    path = tmp_path / "checkpoint.pt"
    save_checkpoint({"v": 1}, path)
    save_checkpoint({"v": 2}, path)
    assert load_checkpoint(path)["v"] == 2 and load_checkpoint(previous_path(path))["v"] == 1
