"""Every Python block of the README runs as written, alone: each as a script of its own in a fresh
interpreter (nothing imported before it), in an empty working directory (a block that needs a
policy trains or builds it itself)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_its_examples():
    assert len(python_blocks()) >= 14


@pytest.mark.parametrize("i", range(len(python_blocks())), ids=lambda i: f"block{i + 1}")
def test_readme_python_block_runs_alone(i, tmp_path):
    code = python_blocks()[i]
    script = tmp_path / f"readme_block_{i + 1}.py"
    script.write_text(code)
    work = tmp_path / "empty"
    work.mkdir()
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("PYTHONPATH", None)  # the installed package, as a user has it
    out = subprocess.run([sys.executable, str(script)], cwd=work, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, f"README block {i + 1} failed alone:\n{out.stderr[-3000:]}\n--- the block:\n{code}"


def test_readme_points_only_inside_the_repository():
    text = README.read_text()
    assert "../" not in text and "shared/" not in text
    root = README.parent
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        if not link.startswith("http"):
            assert (root / link).exists(), link


def test_user_facing_text_names_findings_not_internal_issue_numbers():
    """"Issue 25, candidate 1" means nothing to a reader: the README, RESULTS.md and the library's
    and recipes' text name what was found instead."""
    root = README.parent
    files = [README, root / "RESULTS.md", *sorted((root / "asvrl").rglob("*.py")), *sorted((root / "recipes").rglob("*.py")),
             *sorted((root / "pipeline").rglob("*.py"))]
    hits = [f"{f.relative_to(root)}: {m.group(0)}" for f in files for m in re.finditer(r"\bissues? #?\d+", f.read_text(), re.I)]
    assert not hits, hits
