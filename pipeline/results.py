"""RESULTS.md's and the README's generated blocks: rendered from the data files under docs/, never typed.

    python recipes/results.py --list            # the sections that have a renderer
    python recipes/results.py --write           # re-render every block of RESULTS.md and README.md in place
    python recipes/results.py --check           # exit 1 if a block differs from its data (a test runs this)

A block sits between ``<!-- generated: NAME -->`` and ``<!-- end: NAME -->``. Each section names
its data files and its ``provenance.yaml`` (commit, whether the tree was clean, command, date,
seeds, versions, machine, wall time, and the code it depends on); the block ends with that
provenance line and, computed from git, **stale** when a file under the section's dependencies
changed after its commit. ``record_provenance`` writes a section's provenance beside its data.

The renderers, one function per block (name -> lines, provenance file), in this package:
``tables`` (most tables), ``sweep`` (the sweep's readings), ``sac`` (search and capture),
``flow`` (current and wind), ``deploy`` (hardware in the loop), ``obstacles`` (the obstacle study), ``models`` (system
identification, projection, metric corrections), ``norate`` (the 03/04 follow-up readings) and
``readme`` (the README's bullets); ``common`` holds what they share.
"""

from __future__ import annotations

import argparse
import datetime
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "RESULTS.md"
README = ROOT / "README.md"
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: the pipeline package
from pipeline.common import _load  # noqa: E402  (also reproduce's)
from pipeline.deploy import DEPLOY_SECTIONS  # noqa: E402
from pipeline.flow import FLOW_SECTIONS  # noqa: E402
from pipeline.models import MODEL_SECTIONS  # noqa: E402
from pipeline.norate import NORATE_SECTIONS  # noqa: E402
from pipeline.obstacles import OBSTACLE_SECTIONS  # noqa: E402
from pipeline.readme import README_SECTIONS  # noqa: E402
from pipeline.sac import SAC_SECTIONS  # noqa: E402


def _git(*args: str) -> str | None:
    try:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def record_provenance(path: Path, command: str, seeds, depends_on: list[str], files: list[str], wall_s: float,
                      config: dict | None = None, note: str | None = None, since: str | None = None) -> Path:  # fmt: skip
    """Writes a section's ``provenance.yaml``: what made its data, from which code, on what.

    ``since``: the commit the run started from (recorded as its commit; default: HEAD now).
    ``clean``: no uncommitted change under ``depends_on`` (the code that made the data is the
    commit's; the data files themselves, just written, do not count), and no commit made during the
    run changed anything there either."""
    import yaml

    from asvrl.cli.report import library_versions, machine

    versions = library_versions(("asvrl", "torch", "torchrl", "tensordict", "numpy", "gymnasium", "rsl-rl-lib"))
    moved = bool(since and stale({"commit": since, "depends_on": depends_on}))
    rec = {"commit": _git("rev-parse", "--short", since or "HEAD") or "unknown",
           "clean": not moved and not bool(_git("status", "--porcelain", "--untracked-files=no", "--", *depends_on)),
           "date": datetime.date.today().isoformat(), "command": command, "seeds": list(seeds), "config": config or {},
           "depends_on": depends_on, "files": files, "wall_s": round(wall_s, 1), "versions": versions,
           "machine": machine()}  # fmt: skip
    if note:
        rec["note"] = note
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(rec, sort_keys=False))
    return path


def provenance_line(prov: dict) -> str:
    seeds = prov.get("seeds") or []
    seeds_txt = f"seeds {', '.join(map(str, seeds))}" if seeds else "no seeds (deterministic)"
    tree = "" if prov.get("clean", True) else " (uncommitted changes)"
    return (f"*Data: commit `{prov['commit']}`{tree}, {prov['date']}, {seeds_txt}, {prov['wall_s']:g} s on "
            f"{prov['machine']['cores']} cores; `{prov['command']}`.*")


def depends_on(prov_path: Path, prov: dict) -> list[str]:
    """The code a section's data depend on: the registry's declaration (``pipeline/sections.py``, git
    pathspecs, exclusions included) for the section that writes ``prov_path``, else what the
    provenance recorded."""
    from pipeline.sections import SECTIONS as REGISTRY

    rel = prov_path.resolve().relative_to((ROOT / "docs").resolve()) if prov_path.resolve().is_relative_to(ROOT / "docs") else None
    mine = [s for s in REGISTRY.values() if rel is not None and Path(s.provenance) == rel]
    return list(mine[0].depends_on) if mine else list(prov["depends_on"])


def stale(prov: dict, paths: list[str] | None = None) -> bool | None:
    """Whether code the section depends on (``paths``, else the recorded ``depends_on``) changed
    after its commit (None: no git history here)."""
    if _git("cat-file", "-e", f"{prov['commit']}^{{commit}}") is None:
        return None
    changed = _git("diff", "--name-only", prov["commit"], "HEAD", "--", *(paths or prov["depends_on"]))
    return None if changed is None else bool(changed)


from pipeline.tables import *  # noqa: E402,F403  (the renderers, also as results.NAME)
from pipeline.tables import SECTIONS, _rows  # noqa: E402,F401

SECTIONS.update(README_SECTIONS)
SECTIONS.update(DEPLOY_SECTIONS)
SECTIONS.update(SAC_SECTIONS)
SECTIONS.update(FLOW_SECTIONS)
SECTIONS.update(MODEL_SECTIONS)
SECTIONS.update(NORATE_SECTIONS)
SECTIONS.update(OBSTACLE_SECTIONS)


def _readme_tag(prov_path: Path, with_staleness: bool) -> str:
    """The README's short provenance: data file's commit and date, and whether it is stale."""
    if not prov_path.exists():
        return " *(data: no provenance recorded; `python recipes/reproduce.py --list`)*"
    prov = _load(prov_path)
    flag = " **stale: its code changed since**" if with_staleness and stale(prov, depends_on(prov_path, prov)) else ""
    tree = "" if prov.get("clean", True) else ", uncommitted changes"
    return f" *(data: commit `{prov['commit']}`{tree}, {prov['date']})*{flag}"


def render(name: str, docs: Path = ROOT / "docs", with_staleness: bool = True) -> str:
    """The block ``name`` rendered from its data. Data cannot write markup of the file: an HTML
    comment opener in it (``<!-- end: NAME -->`` in a cell) is escaped, so it never closes a block."""
    return _render_block(name, docs, with_staleness).replace("<!--", "&lt;!--")


def rewrite(text: str) -> str:
    """``text`` with every block it holds rendered anew (the same text again: ``--write`` is idempotent)."""
    for name in blocks(text):
        text = _block(name).sub(lambda m, n=name: m.group(1) + render(n) + "\n" + m.group(3), text)
    return text


def _render_block(name: str, docs: Path, with_staleness: bool) -> str:
    try:
        lines, prov_path = SECTIONS[name](docs)
    except FileNotFoundError as e:  # a regeneration in progress: its section has not run yet
        return (f"*Data missing: `{Path(e.filename).relative_to(docs) if docs in Path(e.filename).parents else e.filename}` "
                f"is not generated yet (`python recipes/reproduce.py --list` shows which section writes it).*")
    if name in README_SECTIONS:  # a bullet of the README: a short tag on its last line
        return "\n".join([*lines[:-1], lines[-1] + _readme_tag(prov_path, with_staleness)])
    if not prov_path.exists():  # data from before the pipeline: say so, every time it is rendered
        lines += ["", f"*Data: no provenance recorded (made before the results pipeline, so not regenerated by the final "
                  f"code). Regenerate: `python recipes/reproduce.py --only {name}`.*"]  # fmt: skip
        return "\n".join(lines)
    prov = _load(prov_path)
    lines += ["", provenance_line(prov)]
    paths = depends_on(prov_path, prov)
    if with_staleness and stale(prov, paths):
        shown = [p for p in dict.fromkeys(paths) if not p.startswith(":(")]
        lines.append(f"**Stale: code it depends on ({', '.join(shown)}) changed since `{prov['commit']}`.**")
    return "\n".join(lines)


def _block(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- generated: {re.escape(name)} -->\n)(.*?)\n?(<!-- end: {re.escape(name)} -->)", re.S)


def blocks(text: str) -> dict[str, str]:
    return {n: m.group(2) for n in SECTIONS if (m := _block(n).search(text))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--list", action="store_true")
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    args = ap.parse_args()
    if args.list:
        texts = {f.name: blocks(f.read_text()) for f in (RESULTS, README)}
        for name, fn in SECTIONS.items():
            where = [f for f, b in texts.items() if name in b]
            print(f"{name}: {fn.__name__} (in {', '.join(where) or 'no file'})")
        return
    bad = []
    for path in (RESULTS, README):
        text = path.read_text()
        if args.write:
            path.write_text(rewrite(text))
        else:
            bad += [f"{path.name}:{n}" for n, body in blocks(text).items() if body != render(n)]
    if bad:
        sys.exit(f"generated blocks differ from their data: {bad}; run python recipes/results.py --write")


if __name__ == "__main__":
    main()
