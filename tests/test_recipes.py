"""The recipes validate their flags, and a run's config.yaml reproduces it."""

import csv
import json
import subprocess
import sys
from pathlib import Path

RECIPES = Path(__file__).resolve().parents[1] / "recipes"


def _run(*args, cwd):
    return subprocess.run([sys.executable, str(RECIPES / args[0]), *args[1:]], capture_output=True, text=True, cwd=cwd)


def test_bad_flags_are_named(tmp_path):
    for args, msg in (
        (("train_ppo.py", "--compile", "maybe"), "expected true or false, got 'maybe'"),
        (("train_ppo.py", "--gamma", "1.5"), "gamma must be in (0, 1]"),
        (("train_ppo.py", "--schedule", "cosine"), "invalid choice: 'cosine'"),
        (("train_ppo.py", "--seeds", "-1"), "expected an integer >= 0"),
        (("ablation.py", "--policy", "p.pt", "--conditions", "04-LDandNRL"), "give it with --policy-norate"),
        (("ablation.py", "--policy", "p.pt", "--conditions", "99-Nope"), "unknown condition(s) ['99-Nope']"),
        (("ablation.py", "--policy", "p.pt", "--stages", "3"), "invalid choice: 3"),
    ):
        out = _run(*args, cwd=tmp_path)
        assert out.returncode == 2 and msg in out.stderr, (args, out.stderr[-500:])


def test_config_yaml_reproduces_the_run_and_the_summary_is_strict_json(tmp_path):
    small = ["--num-envs", "64", "--iterations", "2", "--steps-per-env", "8", "--minibatches", "2", "--compile", "false",
             "--eval-every", "0", "--no-progress"]  # fmt: skip
    a = _run("train_ppo.py", *small, "--dr", "authors", "--out", "a", cwd=tmp_path)
    assert a.returncode == 0, a.stderr[-2000:]
    b = _run("train_ppo.py", "--config", "a/config.yaml", "--out", "b", "--no-progress", "--eval-every", "0", cwd=tmp_path)
    assert b.returncode == 0, b.stderr[-2000:]
    assert (tmp_path / "a" / "config.yaml").read_text() == (tmp_path / "b" / "config.yaml").read_text()
    logs = [list(csv.DictReader(open(tmp_path / d / "train_log.csv"))) for d in ("a", "b")]
    assert [r["mean_step_reward"] for r in logs[0]] == [r["mean_step_reward"] for r in logs[1]]
    summary = (tmp_path / "a" / "summary.json").read_text()
    json.loads(summary, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))  # no NaN tokens
    assert "NaN" not in summary
