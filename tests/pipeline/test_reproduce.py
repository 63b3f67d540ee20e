"""recipes/reproduce.py and its section registry: every section's commands parse with their own
scripts' argument parsers, every generated RESULTS block has a section, and the runner's ordering,
resumption and provenance work on a real (small) section."""

import argparse
import importlib.util
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "recipes"))  # the studies' scripts, whose parsers the sections' commands must pass
sys.path.insert(0, str(ROOT / "benchmarks"))

from pipeline import reproduce, results  # noqa: E402
from pipeline.sections import _NO_FLOW, _NO_HIL, _NO_RUNTIME, SECTIONS, Section  # noqa: E402


class _Parsed(Exception):
    pass


def _stop_after_parsing(monkeypatch) -> None:
    real = argparse.ArgumentParser.parse_args

    def parse(self, args=None, namespace=None):
        real(self, args, namespace)
        raise _Parsed

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse)


def _parse(tokens: list[str], monkeypatch) -> None:
    """Parses ``python SCRIPT ARGS`` / ``python -m asvrl CMD ARGS`` with the real parser (argparse
    rejects an unknown flag or a bad choice with SystemExit, which fails the test)."""
    assert tokens[0] == "python"
    if tokens[1] == "-m":
        assert tokens[2] == "asvrl"
        cmd, argv = tokens[3], tokens[4:]
    else:
        script = ROOT / tokens[1]
        assert script.exists(), f"{tokens[1]} does not exist"
        wrapper = re.search(r'command_main\("(\w+)"\)', script.read_text())
        if wrapper is None:  # a script with its own parser in main()
            spec = importlib.util.spec_from_file_location(f"_script_{script.stem}", script)
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
            _stop_after_parsing(monkeypatch)
            monkeypatch.setattr(sys, "argv", [str(script), *tokens[2:]])
            with pytest.raises(_Parsed):
                mod.main()
            return
        cmd, argv = wrapper.group(1), tokens[2:]
    from asvrl.cli import build_parser

    parser = build_parser()
    _stop_after_parsing(monkeypatch)
    with pytest.raises(_Parsed):
        parser.parse_args([cmd, *argv])


def _commands():
    for s in SECTIONS.values():
        for i, cmd in enumerate(s.commands):
            yield pytest.param(s, cmd, id=f"{s.name}-{i}")


@pytest.mark.parametrize("sec,cmd", list(_commands()))
def test_every_command_parses_with_its_script(sec: Section, cmd: str, monkeypatch):
    _parse(shlex.split(cmd.format(docs="docs", runs="runs/reproduce")), monkeypatch)


def test_registry_covers_every_rendered_block_and_is_well_formed():
    text = (ROOT / "RESULTS.md").read_text() + (ROOT / "README.md").read_text()
    rendered = {b for s in SECTIONS.values() for b in s.blocks}
    assert set(results.blocks(text)) == rendered  # every block has a section, every section's block is shown
    assert set(results.SECTIONS) <= rendered
    for s in SECTIONS.values():
        assert s.files and s.provenance and s.est_s > 0
        assert all(n in SECTIONS for n in s.needs), s.name
        paths = [d.split(")", 1)[1] if d.startswith(":(") else d for d in s.depends_on]  # a pathspec exclusion names a path too
        # an exclusion may name a module that moved away since (git knows it): its data predate the move
        gone = [d for d in paths if not (ROOT / d).exists()]
        moved = [d for d in gone if any(e.endswith(")" + d) for e in s.depends_on) and subprocess.run(
            ["git", "-C", str(ROOT), "log", "-1", "--format=%h", "--", d], capture_output=True, text=True).stdout.strip()]  # fmt: skip
        assert gone == moved, (s.name, [d for d in gone if d not in moved])
    # dependency order: a needed section runs first when both are asked
    names = [s.name for s in reproduce.order(["norate-study", "sweep", "stage-gap"])]
    assert names.index("sweep") < names.index("norate-study")
    waves = reproduce._waves(reproduce.order(["norate-study", "sweep", "stage-gap"]))
    assert [sorted(s.name for s in w) for w in waves] == [["stage-gap", "sweep"], ["norate-study"]]
    with pytest.raises(KeyError, match="unknown section"):
        reproduce.order(["nope"])


def test_a_small_section_runs_records_provenance_and_resumes(tmp_path, monkeypatch):
    # a real section of the registry's shape: the stage-1 rows of the stored step responses
    script = tmp_path / "steps.py"
    script.write_text("import sys, csv\n"
                      "sys.path.insert(0, 'recipes')\n"
                      "from stage_gap import step_responses\n"
                      "rows = step_responses(models=('stage 1 (identified model)',))\n"
                      "w = csv.DictWriter(open(sys.argv[1], 'w', newline=''), fieldnames=list(rows[0]))\n"
                      "w.writeheader(); w.writerows(rows)\n")  # fmt: skip
    sec = Section("step-responses", "test", (f"python {script} {{docs}}/step_responses.csv",), ("step_responses.csv",),
                  "step_responses.provenance.yaml", ("asvrl/envs", "recipes/stage_gap.py"), (), 5, deterministic=True)  # fmt: skip
    monkeypatch.setitem(SECTIONS, sec.name, sec)
    docs = tmp_path / "docs"
    rows = reproduce.reproduce([sec.name], docs, tmp_path / "runs", progress=False)
    assert rows[0]["status"] == "regenerated"
    # bit for bit the stored data (its header and its stage-1 rows)
    stored = (ROOT / "docs" / "step_responses.csv").read_text().splitlines(keepends=True)
    ours = (docs / "step_responses.csv").read_text().splitlines(keepends=True)
    assert ours == [stored[0]] + [ln for ln in stored[1:] if ",stage 1 (identified model)," in ln] and len(ours) == 3
    prov = yaml.safe_load((docs / sec.provenance).read_text())
    assert prov["command"].startswith("python ") and prov["files"][0].endswith("step_responses.csv")
    assert prov["depends_on"] == ["asvrl/envs", "recipes/stage_gap.py"] and prov["machine"]["cores"] >= 1
    # resumable: a provenance of this commit from a clean tree is up to date, else the section reruns
    prov["clean"], prov["commit"] = True, results._git("rev-parse", "--short", "HEAD")
    (docs / sec.provenance).write_text(yaml.safe_dump(prov))
    assert reproduce.reproduce([sec.name], docs, tmp_path / "runs", progress=False)[0]["status"] == "up to date"
    prov["commit"] = "0000000"
    (docs / sec.provenance).write_text(yaml.safe_dump(prov))
    assert not reproduce.up_to_date(sec, docs)
    # an older commit counts when nothing under the section's depends_on moved since (committed or
    # not): the repository's first commit and the one before HEAD, against git asked directly
    from dataclasses import replace

    commits = {results._git("rev-list", "--max-parents=0", "HEAD").splitlines()[0], results._git("rev-parse", "HEAD~1")}
    for commit in commits - {None, ""}:
        prov["commit"] = commit[:7]
        (docs / sec.provenance).write_text(yaml.safe_dump(prov))
        for deps in (("asvrl/envs", "recipes/stage_gap.py"), ("tests/__init__.py",)):
            moved = results._git("diff", "--name-only", commit, "HEAD", "--", *deps)
            dirty = results._git("status", "--porcelain", "--untracked-files=no", "--", *deps)
            assert reproduce.up_to_date(replace(sec, depends_on=deps), docs) == (moved == dirty == ""), (commit, deps)


def test_a_rerun_section_starts_from_empty_outputs(tmp_path, monkeypatch):
    # a script that appends (as the benchmarks do): a rerun must not stack rows on the last run's
    cmd = "python -c \"import sys; open(sys.argv[1], 'a').write('row\\n')\" {docs}/rows.txt"
    sec = Section("appends", "test", (cmd,), ("rows.txt",), "rows.provenance.yaml", ("recipes/reproduce.py",), (), 1)
    monkeypatch.setitem(SECTIONS, sec.name, sec)
    docs = tmp_path / "docs"
    for _ in range(2):
        assert reproduce.reproduce([sec.name], docs, tmp_path / "runs", force=True, progress=False)[0]["status"] == "regenerated"
    assert (docs / "rows.txt").read_text() == "row\n"


def test_a_section_whose_needed_runs_are_gone_says_so_before_it_runs(tmp_path):
    # the registry's hil section reads the sweep's trial policies from the scratch runs folder
    hil, runs, docs = SECTIONS["hil"], tmp_path / "runs", tmp_path / "docs"
    expected = [f"{runs}/sweep_results/trials/rate_limited-seed{k}/policy.pt" for k in range(5)]
    assert reproduce.missing_inputs(hil, docs, runs) == expected
    with pytest.raises(RuntimeError, match=r"section 'hil' reads .*rate_limited-seed0/policy.pt.*--only sweep --force"):
        reproduce.run_section(hil, docs, runs, None, print)
    assert not (runs / "logs" / "hil.log").exists()  # nothing ran
    for p in expected[:4]:
        Path(p).parent.mkdir(parents=True)
        Path(p).write_bytes(b"")
    assert reproduce.missing_inputs(hil, docs, runs) == expected[4:]
    # globs count when they match; a section's own outputs (--out {runs}/X) are not inputs
    assert reproduce.missing_inputs(SECTIONS["norate-study"], docs, runs) == [
        f"{runs}/sweep_results/trials/no_rate_limit-seed*/policy.pt", f"{runs}/sweep_results/trials/no_rate_limit_paperdr-seed*/policy.pt"]
    assert reproduce.missing_inputs(SECTIONS["flow-ablation"], docs, runs) == []
    assert reproduce.missing_inputs(SECTIONS["sweep"], docs, runs) == []


def _importers(pattern: str) -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for d in ("asvrl", "recipes", "benchmarks") for p in (ROOT / d).rglob("*.py")
                  if re.search(pattern, p.read_text()))  # fmt: skip


def test_only_the_flow_study_imports_the_flow_evaluation():
    """``asvrl/evaluation/flow.py`` is excluded from the other sections' dependencies (``_EVAL``):
    that holds while nothing but the flow study imports it."""
    assert _importers(r"evaluation\.flow\b|evaluation import[^\n]*\bflow\b") == ["recipes/flow_study.py"]
    for sec in SECTIONS.values():  # a section depending on asvrl/evaluation names flow.py either way
        if "asvrl/evaluation" in sec.depends_on:
            assert ("asvrl/evaluation/flow.py" in sec.depends_on) != (_NO_FLOW in sec.depends_on), sec.name


def test_only_train_runs_the_validation_suite():
    """The validation suite is excluded from the obstacle sections' dependencies: only ``asvrl train``
    (``asvrl/cli/train.py``) imports it."""
    assert _importers(r"evaluation\.validation\b|evaluation import[^\n]*\bvalidation\b") == ["asvrl/cli/train.py"]


def test_only_the_hil_sections_run_the_hil_package_and_the_runtime():
    """``asvrl/deploy/hil`` is excluded from the other sections' dependencies: outside the package
    only ``asvrl hil`` (``asvrl/cli/hil.py``, which ``recipes/hil.py`` runs) and the hostile-sender
    recipe import it, and ``asvrl/deploy/__init__.py`` does not."""
    outside = [p for p in _importers(r"deploy\.hil\b|deploy import[^\n]*\bhil\b") if not p.startswith("asvrl/deploy/hil/")]
    assert outside == ["asvrl/cli/hil.py", "recipes/hil_hostile.py"], outside
    # and the onboard runtime: run by the HIL's runtime side and the bundle-latency benchmark only
    outside = [p for p in _importers(r"deploy\.runtime\b|\bOnboardController\b") if not p.startswith("asvrl/deploy/")]
    assert outside == ["benchmarks/bundle_latency.py"], outside
    for sec in SECTIONS.values():
        runs_hil = any(re.search(r"recipes/hil(_hostile)?\.py|asvrl hil", c) for c in sec.commands)
        runs_runtime = runs_hil or any("benchmarks/performance_table.py" in c for c in sec.commands)
        if "asvrl/deploy" in sec.depends_on:
            assert (_NO_HIL not in sec.depends_on) == runs_hil, sec.name
            assert (_NO_RUNTIME not in sec.depends_on) == runs_runtime, sec.name
    assert "bundle_latency" in (ROOT / "benchmarks" / "performance_table.py").read_text()


def _two_file_section(tmp_path, monkeypatch, fail: bool = False):
    code = "import sys; open(sys.argv[1], 'w').write('new a'); open(sys.argv[2], 'w').write('new b')"
    if fail:
        code = "import sys; open(sys.argv[1], 'w').write('half'); sys.exit(3)"
    cmd = f"python -c {shlex.quote(code)} {{docs}}/a.txt {{docs}}/b.txt"
    sec = Section("two-files", "test", (cmd,), ("a.txt", "b.txt"), "two.provenance.yaml", ("recipes/reproduce.py",), (), 1)
    monkeypatch.setitem(SECTIONS, sec.name, sec)
    return sec


def test_a_failing_rerun_leaves_the_stored_files_as_they_were(tmp_path, monkeypatch):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "a.txt").write_text("old a")
    (docs / "b.txt").write_text("old b")
    sec = _two_file_section(tmp_path, monkeypatch, fail=True)
    with pytest.raises(RuntimeError, match="exited 3"):
        reproduce.run_section(sec, docs, tmp_path / "runs", None, lambda m: None)
    assert (docs / "a.txt").read_text() == "old a" and (docs / "b.txt").read_text() == "old b"
    assert sorted(p.name for p in docs.iterdir()) == ["a.txt", "b.txt"]  # nothing set aside left behind
    # a rerun killed (SIGKILL) after setting the files aside, with a half-written new one: the next
    # run starts from the stored files again
    (docs / "a.txt").replace(docs / ".a.txt.before-rerun")
    (docs / "a.txt").write_text("half")
    with pytest.raises(RuntimeError, match="exited 3"):
        reproduce.run_section(sec, docs, tmp_path / "runs", None, lambda m: None)
    assert (docs / "a.txt").read_text() == "old a" and sorted(p.name for p in docs.iterdir()) == ["a.txt", "b.txt"]
    sec = _two_file_section(tmp_path, monkeypatch)
    reproduce.run_section(sec, docs, tmp_path / "runs", None, lambda m: None)
    assert (docs / "a.txt").read_text() == "new a" and sorted(p.name for p in docs.iterdir()) == ["a.txt", "b.txt"]


def test_what_makes_a_section_current_and_what_does_not(tmp_path, monkeypatch):
    """Up to date only with every file there, from a clean tree, with nothing under depends_on
    changed (committed or not); --force reruns even then."""
    docs = tmp_path / "docs"
    sec = _two_file_section(tmp_path, monkeypatch)
    assert reproduce.reproduce([sec.name], docs, tmp_path / "runs", progress=False)[0]["status"] == "regenerated"
    prov = yaml.safe_load((docs / sec.provenance).read_text())
    prov["clean"], prov["commit"] = True, results._git("rev-parse", "--short", "HEAD")
    (docs / sec.provenance).write_text(yaml.safe_dump(prov))
    real_git = reproduce._git
    monkeypatch.setattr(reproduce, "_git", lambda *a: "" if a[0] == "status" else real_git(*a))  # a clean tree
    assert reproduce.up_to_date(sec, docs)
    assert reproduce.reproduce([sec.name], docs, tmp_path / "runs", force=True, progress=False)[0]["status"] == "regenerated"
    (docs / sec.provenance).write_text(yaml.safe_dump({**prov, "clean": False}))  # made from a dirty tree
    assert not reproduce.up_to_date(sec, docs)
    (docs / sec.provenance).write_text(yaml.safe_dump(prov))
    assert reproduce.up_to_date(sec, docs)
    (docs / "b.txt").unlink()  # one of its files gone
    assert not reproduce.up_to_date(sec, docs)
    (docs / "b.txt").write_text("b")
    # an uncommitted change under depends_on: git status names it
    monkeypatch.setattr(reproduce, "_git", lambda *a: " M recipes/reproduce.py" if a[0] == "status" else real_git(*a))
    assert not reproduce.up_to_date(sec, docs)


def test_reproduce_quotes_the_folders_it_pastes_into_shell_lines(tmp_path):
    line = reproduce._fmt("python x.py --out {docs}/t.csv --work {runs}/w", tmp_path / "my docs; rm -rf ~", tmp_path / "r$(x)")
    words = shlex.split(line)
    assert words[3] == f"{tmp_path}/my docs; rm -rf ~/t.csv" and words[5] == f"{tmp_path}/r$(x)/w"


def test_a_data_cell_cannot_write_a_block_marker(monkeypatch):
    """A cell holding ``<!-- end: NAME -->`` renders escaped: --write is idempotent and --check holds."""
    name = next(iter(results.SECTIONS))
    monkeypatch.setitem(results.SECTIONS, name, lambda docs: ([f"| x | <!-- end: {name} --> <!-- generated: {name} --> |"],
                                                             ROOT / "docs" / "no.provenance.yaml"))  # fmt: skip
    text = f"before\n<!-- generated: {name} -->\nold\n<!-- end: {name} -->\nafter\n"
    once = results.rewrite(text)
    assert results.rewrite(once) == once and once.count("<!--") == 2 and once.endswith("after\n")
    assert results.blocks(once)[name] == results.render(name)


@pytest.mark.parametrize("text,why", [
    ("commit: [unclosed", "unreadable"),
    ("- just\n- a list\n", "not a mapping"),
    ("commit: --output=/tmp/x\nclean: true\n", "is not a git hash"),
    ("commit: abcdef0\ndepends_on: asvrl\n", "depends_on is not a list"),
])  # fmt: skip
def test_a_corrupt_provenance_is_named_and_redone_never_a_traceback(tmp_path, monkeypatch, capsys, text, why):
    docs = tmp_path / "docs"
    sec = _two_file_section(tmp_path, monkeypatch)
    docs.mkdir()
    for f in sec.files:
        (docs / f).write_text("x")
    (docs / sec.provenance).write_text(text)
    assert not reproduce.up_to_date(sec, docs)
    reproduce.list_sections(docs)
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("two-files"))
    assert f"provenance {why}" in line or why in line
    (docs / sec.provenance).write_bytes(bytes(range(256)))
    reproduce.list_sections(docs)
    assert "provenance unreadable" in capsys.readouterr().out
