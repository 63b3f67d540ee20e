"""Regenerate RESULTS.md's data from nothing: every section of ``pipeline/sections.py``, on embedded
defaults, resumable, with a progress bar and an ETA.

    python recipes/reproduce.py --list                      # every section: cost, provenance, stale?
    python recipes/reproduce.py --only stage-gap sysid      # those sections (in dependency order)
    python recipes/reproduce.py                             # all of them (make results)
    python recipes/reproduce.py --parallel 4 --backend ray  # independent sections side by side on Ray

A section runs its commands from the repository root, writes its data under ``--docs`` (``docs``;
give another folder to compare a rerun with the stored data) and its policies and intermediate runs
under ``--runs`` (``runs/reproduce``), then its ``provenance.yaml`` (commit and whether the tree was
clean, command, config, seeds, versions, machine, wall time, the code it depends on and the files it
wrote) and, when ``--docs`` is the repository's, re-renders RESULTS.md's blocks. A section whose
files all exist, made from a clean tree by a commit after which nothing under its ``depends_on``
changed, is skipped (``--force`` reruns it), so an interrupted regeneration picks up where it
stopped, across sessions and commits; the sweep inside a section resumes
per trial. With ``--parallel N`` each command gets one torch thread; ``--backend ray`` uses a Ray
cluster (``ray.init(address=...)`` with ``--address``, else a local one), so a user with K nodes
runs up to K x cores sections at once.

(``python -m asvrl reproduce`` is the main job: a small demo on embedded defaults, not this.)
"""

from __future__ import annotations

import argparse
import glob
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: the pipeline package

from pipeline.results import _git, _load, record_provenance, stale  # noqa: E402
from pipeline.sections import SECTIONS, Section, section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _fmt(cmd: str, docs: Path, runs: Path) -> str:
    """A section's shell line with ``{docs}`` and ``{runs}`` filled in, each quoted for the shell."""
    return cmd.format(docs=shlex.quote(_rel(docs)), runs=shlex.quote(_rel(runs)))


def _rel(p: Path) -> str:
    p = p.resolve()
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def read_provenance(path: Path) -> tuple[dict | None, str | None]:
    """A section's provenance and, when it cannot be trusted, why (``(None, why)``): a file that is
    not YAML, not a mapping, or whose commit is not a git hash (it is handed to git)."""
    if not path.exists():
        return None, None
    try:
        prov = _load(path)
    except Exception as e:  # noqa: BLE001 - a YAML error, a binary file: named, never a traceback
        return None, f"unreadable ({type(e).__name__})"
    if not isinstance(prov, dict):
        return None, "not a mapping"
    commit = prov.get("commit")
    if commit is not None and not re.fullmatch(r"[0-9a-f]{7,40}", str(commit)):
        return None, f"commit {str(commit)[:20]!r} is not a git hash"
    if not isinstance(prov.get("depends_on", []), list):
        return None, "depends_on is not a list"
    return prov, None


def status(s: Section, docs: Path) -> dict:
    """What is on disk for ``s``: its provenance (or None, with ``problem`` saying why when the file
    is there but cannot be trusted: the section is then redone), whether every file exists, stale?"""
    prov, problem = read_provenance(docs / s.provenance)
    have = all((docs / f).exists() for f in s.files)
    return {"provenance": prov, "problem": problem, "files": have,
            "stale": stale(prov, list(s.depends_on)) if prov and "depends_on" in prov else None}  # fmt: skip


def up_to_date(s: Section, docs: Path) -> bool:
    """Nothing to redo: every file there, made from a clean tree by a commit after which nothing
    under the section's ``depends_on`` changed (committed or not). A regeneration can so span
    sessions and commits: a section is redone only when its own code moved."""
    st = status(s, docs)
    prov = st["provenance"]
    if not (prov and st["files"] and prov.get("clean") and prov.get("commit")):
        return False
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", *s.depends_on)
    return stale({"commit": str(prov["commit"]), "depends_on": list(s.depends_on)}) is False and dirty == ""


def order(names: list[str]) -> list[Section]:
    """The sections in dependency order (a needed section that is also asked for runs first)."""
    asked = [section(n) for n in names]
    done: list[Section] = []

    def visit(s: Section, path: tuple[str, ...] = ()) -> None:
        if s.name in path:
            raise ValueError(f"sections need each other in a circle: {' -> '.join((*path, s.name))}")
        for n in s.needs:
            if n in names:
                visit(section(n), (*path, s.name))
        if s not in done:
            done.append(s)

    for s in asked:
        visit(s)
    return done


def missing_inputs(s: Section, docs: Path, runs: Path) -> list[str]:
    """The ``{runs}`` paths (globs allowed) that ``s`` reads from the sections it needs and that are
    not there: a ``{runs}/X/...`` argument is an input unless one of ``s``'s own commands writes
    ``{runs}/X`` (``--out``/``--work``). ``runs`` is scratch, so a fresh checkout has none of them."""
    words = [shlex.split(c) for c in s.commands]
    own = {w[i + 1].split("/")[1] for w in words for i in range(len(w) - 1)
           if w[i] in ("--out", "--work") and w[i + 1].startswith("{runs}/")}  # fmt: skip
    reads = [t for w in words for t in w if t.startswith("{runs}/") and t.split("/")[1] not in own]
    return [p for p in dict.fromkeys(_fmt(t, docs, runs) for t in reads) if not glob.glob(str(ROOT / p))]


def run_section(s: Section, docs: Path, runs: Path, threads: int | None, log) -> float:
    """Runs ``s``'s commands in order; returns the wall time. A failing command raises ``RuntimeError``
    naming it and the log file; a missing input from a needed section raises before anything runs."""
    missing = missing_inputs(s, docs, runs)
    if missing:
        raise RuntimeError(
            f"section {s.name!r} reads {', '.join(missing)}, which the section(s) it needs ({', '.join(s.needs)}) "
            f"leave under the runs folder and which is not there (runs/ is scratch: a fresh checkout has none): "
            f"regenerate it with `--only {' '.join(s.needs)} --force` first")
    env = dict(os.environ)
    if threads is not None:
        env.update(OMP_NUM_THREADS=str(threads), MKL_NUM_THREADS=str(threads), ASVRL_THREADS=str(threads))
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    runs.mkdir(parents=True, exist_ok=True)
    # the stored files are set aside, not deleted (no earlier output left to append to): a run that
    # fails or leaves one out puts them all back
    kept = []
    for f in s.files:
        p = docs / f
        p.parent.mkdir(parents=True, exist_ok=True)
        aside = p.with_name(f".{p.name}.before-rerun")
        if aside.exists():  # a rerun killed before it could put them back: the stored file wins
            aside.replace(p)
        if p.exists():
            p.replace(aside)
            kept.append((p, aside))
    logfile = runs / "logs" / f"{s.name}.log"
    logfile.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        with logfile.open("a") as out:
            for cmd in s.commands:
                line = _fmt(cmd, docs, runs)
                log(f"[{s.name}] {line}")
                out.write(f"$ {line}\n")
                out.flush()
                rc = subprocess.run(line, shell=True, cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT).returncode
                if rc:
                    raise RuntimeError(f"section {s.name!r}: `{line}` exited {rc}; see {logfile}")
        missing = [f for f in s.files if not (docs / f).exists()]
        if missing:
            raise RuntimeError(f"section {s.name!r} ran but did not write {missing} under {docs}")
    except BaseException:
        for p, aside in kept:
            aside.replace(p)
        raise
    for _, aside in kept:
        aside.unlink(missing_ok=True)
    return time.perf_counter() - t0


def finish(s: Section, docs: Path, runs: Path, wall_s: float, since: str | None = None) -> None:
    """Writes ``s``'s provenance (after checking it wrote every file it promises); ``since``: the
    commit it started from (a commit made while it ran is not the one that made its data)."""
    missing = [f for f in s.files if not (docs / f).exists()]
    if missing:
        raise RuntimeError(f"section {s.name!r} ran but did not write {missing} under {docs}")
    record_provenance(docs / s.provenance, "; ".join(_fmt(c, docs, runs) for c in s.commands), s.seeds,
                      list(s.depends_on), [f"{_rel(docs)}/{f}" for f in s.files], wall_s, s.config, since=since)  # fmt: skip


def one_section(name: str, docs: str, runs: str, threads: int | None) -> dict:
    """Runs and records one section (a module-level function: a Ray worker can import it)."""
    s = section(name)
    since = _git("rev-parse", "HEAD")
    wall = run_section(s, Path(docs), Path(runs), threads, lambda m: print(m, flush=True))
    finish(s, Path(docs), Path(runs), wall, since)
    return {"section": name, "status": "regenerated", "wall_s": round(wall, 1)}


def _render(docs: Path) -> None:
    if docs.resolve() == (ROOT / "docs").resolve():
        subprocess.run([sys.executable, str(ROOT / "recipes" / "results.py"), "--write"], cwd=ROOT, check=True)


def _waves(todo: list[Section]) -> list[list[Section]]:
    """Groups ``todo`` so that no section shares a wave with one it needs."""
    waves: list[list[Section]] = []
    placed: dict[str, int] = {}
    for s in todo:
        w = max((placed[n] + 1 for n in s.needs if n in placed), default=0)
        placed[s.name] = w
        while len(waves) <= w:
            waves.append([])
        waves[w].append(s)
    return waves


def _map(names: list[str], docs: Path, runs: Path, parallel: int, backend: str, address: str | None) -> list[dict]:
    args = [(n, str(docs), str(runs), 1 if parallel > 1 else None) for n in names]
    if parallel <= 1:
        return [one_section(*a) for a in args]
    if backend == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(address=address, include_dashboard=False,
                     runtime_env={"env_vars": {"PYTHONPATH": str(ROOT)}})  # fmt: skip
        remote = ray.remote(num_cpus=1)(one_section)
        return ray.get([remote.remote(*a) for a in args])
    from concurrent.futures import ThreadPoolExecutor  # the work is in subprocesses

    with ThreadPoolExecutor(parallel) as pool:
        return list(pool.map(lambda a: one_section(*a), args))


def reproduce(names: list[str], docs: Path, runs: Path, force: bool = False, parallel: int = 1,
              backend: str = "local", address: str | None = None, progress: bool = True) -> list[dict]:  # fmt: skip
    """Regenerates ``names`` (see the module docstring); one result row per section."""
    from tqdm.auto import tqdm

    todo = order(names)
    skip = [s for s in todo if not force and up_to_date(s, docs)]
    run = [s for s in todo if s not in skip]
    bar = tqdm(total=round(sum(s.est_s for s in run)), unit="s(est)", disable=not progress, desc="reproduce")
    rows = [{"section": s.name, "status": "up to date", "wall_s": 0.0} for s in skip]
    try:
        for wave in _waves(run):
            for i in range(0, len(wave), max(parallel, 1)):
                batch = wave[i:i + max(parallel, 1)]
                bar.set_postfix_str(", ".join(s.name for s in batch))
                for row in _map([s.name for s in batch], docs, runs, parallel, backend, address):
                    rows.append(row)
                    bar.update(round(section(row["section"]).est_s))
                _render(docs)
    finally:
        bar.close()
    return rows


def list_sections(docs: Path) -> None:
    total = 0.0
    for s in SECTIONS.values():
        st = status(s, docs)
        prov = st["provenance"]
        made = f"commit {prov.get('commit', '?')}{'' if prov.get('clean') else '+'} {prov.get('date', '')}" \
            if prov else f"provenance {st['problem']}" if st["problem"] else "no provenance"  # fmt: skip
        flag = {True: "STALE", False: "current", None: "-"}[st["stale"]]
        total += s.est_s
        files = "files ok" if st["files"] else "files missing"
        needs = f" needs {', '.join(s.needs)}" if s.needs else ""
        print(f"{s.name:20s} ~{s.est_s / 60:5.1f} min  {made:32s} {flag:8s} {files}{needs}")
    print(f"{len(SECTIONS)} sections, ~{total / 3600:.1f} h on this 2-core machine one at a time")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--list", action="store_true", help="list every section and exit")
    ap.add_argument("--only", nargs="+", metavar="SECTION", help="these sections (default: all)")
    ap.add_argument("--docs", default="docs", help="where the data go (default docs: the repository's)")
    ap.add_argument("--runs", default="runs/reproduce", help="policies and intermediate runs")
    ap.add_argument("--force", action="store_true", help="rerun sections that are up to date")
    ap.add_argument("--parallel", type=int, default=1, help="sections at once (one thread each)")
    ap.add_argument("--backend", choices=("local", "ray"), default="local")
    ap.add_argument("--address", default=None, help="a Ray cluster's address (with --backend ray)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    docs, runs = (ROOT / args.docs) if not Path(args.docs).is_absolute() else Path(args.docs), Path(args.runs)
    if args.list:
        list_sections(docs)
        return
    if args.parallel < 1:
        ap.error("--parallel must be >= 1")
    try:
        rows = reproduce(args.only or list(SECTIONS), docs, runs if runs.is_absolute() else ROOT / runs, args.force,
                         args.parallel, args.backend, args.address, not args.no_progress)  # fmt: skip
    except (KeyError, ValueError, RuntimeError) as e:
        raise SystemExit(f"reproduce: {e}") from None
    for r in rows:
        print(f"{r['section']:20s} {r['status']:12s} {r['wall_s']:8.1f} s")


if __name__ == "__main__":
    main()
