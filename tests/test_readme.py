"""Every Python block of the README runs as written, alone: each in a fresh namespace, in a fresh
working directory (a block that needs a policy trains or builds it itself)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_its_examples():
    assert len(python_blocks()) >= 14


@pytest.mark.parametrize("i", range(len(python_blocks())), ids=lambda i: f"block{i + 1}")
def test_readme_python_block_runs_alone(i, tmp_path, monkeypatch):
    code = python_blocks()[i]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__readme__"}
    try:
        exec(compile(code, f"README.md block {i + 1}", "exec"), namespace)
    except Exception as e:  # name the block that failed
        raise AssertionError(f"README block {i + 1} failed alone: {type(e).__name__}: {e}\n{code}") from e


def test_readme_points_only_inside_the_repository():
    text = README.read_text()
    assert "../" not in text and "shared/" not in text
    root = README.parent
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        if not link.startswith("http"):
            assert (root / link).exists(), link
