"""RESULTS.md's generated blocks equal what their renderers make of the data under docs/ (a hand
edit, or a data file changed without re-rendering, fails here), and the renderers by hand."""

import importlib.util
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("results", ROOT / "recipes" / "results.py")
results = importlib.util.module_from_spec(spec)
spec.loader.exec_module(results)


def _without_staleness(text: str) -> str:
    return "\n".join(ln for ln in text.splitlines() if not ln.startswith("**Stale:"))


def test_every_generated_block_is_what_its_data_renders():
    stored = results.blocks(results.RESULTS.read_text())
    assert set(stored) == set(results.SECTIONS)  # every renderer has its block
    for name, body in stored.items():
        assert _without_staleness(body) == _without_staleness(results.render(name)), f"re-render {name}"


def test_time_to_policy_table_by_hand(tmp_path):
    d = tmp_path / "time_to_policy"
    d.mkdir()
    cols = ["trainer", "config", "seed", "solve_train_s", "solve_env_steps", "s_per_iteration", *(f"s{s}_{k}" for s in (1, 2)
            for k in ("NT", "NE_20Hz", "ER", "SR"))]  # fmt: skip
    vals = [["asvrl", "fast", 0, 20.0, 1000000, 0.2, 2, 30, 0.1, 1, 2, 32, 0.2, 1],
            ["asvrl", "fast", 1, 30.0, 3000000, 0.4, 4, 34, 0.3, 1, 2, 36, 0.4, 0.8],
            ["asvrl", "fast", 2, "", "", 0.3, 3, 32, 0.2, 1, 2, 34, 0.3, 0.9]]  # fmt: skip
    (d / "runs.csv").write_text("\n".join(",".join(map(str, r)) for r in [cols, *vals]) + "\n")
    lines, _ = results.time_to_policy(tmp_path)
    assert lines[2] == ("| asvrl | fast | 2 of 3 | 25.0 (20.0–30.0) | 2.00 M | 0.30 | 3.00 / 32.00 / 0.20 / 1.00 | "
                        "2.00 / 34.00 / 0.30 / 0.90 |")  # fmt: skip


def test_a_section_is_stale_when_its_code_changed_after_its_commit():
    if subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True).returncode:
        pytest.skip("no git history here")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert results.stale({"commit": head, "depends_on": ["asvrl/spec"]}) is False
    first = subprocess.run(["git", "-C", str(ROOT), "rev-list", "--max-parents=0", "HEAD"], capture_output=True,
                           text=True).stdout.split()  # fmt: skip
    if first and results.stale({"commit": first[0], "depends_on": ["asvrl"]}) is not None:
        assert results.stale({"commit": first[0], "depends_on": ["asvrl"]}) is True
    line = results.provenance_line({"commit": "abc1234", "clean": False, "date": "2026-12-18", "seeds": [0, 1],
                                    "wall_s": 12.0, "machine": {"cores": 2}, "command": "x"})  # fmt: skip
    assert re.fullmatch(r"\*Data: commit `abc1234` \(uncommitted changes\), 2026-12-18, seeds 0, 1, 12 s on 2 cores; `x`\.\*", line)


def test_env_throughput_table_by_hand(tmp_path):
    d = tmp_path / "benchmarks"
    d.mkdir()
    head = "threads,num_envs,actions,variant,blocks,steps_per_s,x_raw,resets_per_step"
    rows = ["2,4096,random,raw torch loop (eager),10,1000000,1.0,",
            "2,4096,random,\"ASVEnv, native auto-reset\",10,900000,0.9,0.2",
            "2,4096,random,\"train stack, native auto-reset\",10,600000,0.6,0.2",
            "2,4096,random,gymnasium make_vec (01-Ideal),10,300000,0.3,0.2",
            "2,4096,random,torchrl stack (01-Ideal),10,400000,0.4,0.2",
            "2,4096,steer,raw torch loop (eager),10,2000000,1.0,",
            "2,4096,steer,\"ASVEnv, native auto-reset\",10,1600000,0.8,25.0",
            "2,4096,steer,\"train stack, native auto-reset\",10,1000000,0.5,24.9",
            "2,4096,steer,gymnasium make_vec (01-Ideal),10,500000,0.25,24.6",
            "2,4096,steer,torchrl stack (01-Ideal),10,1000000,0.5,24.7"]  # fmt: skip
    (d / "env_throughput.csv").write_text("\n".join([head, *rows]) + "\n")
    lines, prov = results.env_throughput(tmp_path)
    assert lines[0] == "| variant | random: steps/s | random: × raw | steer: steps/s | steer: × raw | target |"
    # 0.9 meets 0.85 at random only, so the target is missed; make_vec / torchrl = 0.75 and 0.50
    assert lines[3] == "| ASVEnv, native auto-reset | 900,000 | 0.90 | 1,600,000 | 0.80 | ≥ 0.85 × ✗ |"
    assert "random 0.75 ×, steer 0.50 ×" in lines[-1] and "random 0.2, steer 24.9" in lines[-1]
    assert prov == d / "env_throughput.provenance.yaml"


def test_performance_table_by_hand(tmp_path):
    d = tmp_path / "benchmarks"
    d.mkdir()
    (d / "performance.csv").write_text("what,measured,unit,same_run,target,met\n"
                                       "policy latency,17.5,µs,the bare MLP 9.0 µs,≤ 15 µs,no\n"
                                       "transform,3.0,%,,,\n")  # fmt: skip
    lines, _ = results.performance(tmp_path)
    assert lines[2:] == ["| policy latency | 17.5 µs | the bare MLP 9.0 µs | ≤ 15 µs | ✗ |", "| transform | 3.0 % |  |  |  |"]
