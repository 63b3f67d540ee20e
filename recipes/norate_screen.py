"""Why the no-rate-limit policy does not weave here, candidates 2-5: what in the authors' training would make the no-rate-limit policy weave?

    python recipes/norate_screen.py --candidates old-thrust rescale --seeds 0 1 --out docs/norate_screen

Each candidate is ``train-authors-norate`` (the sweep's no_rate_limit variant) with one change,
trained with the paper's PPO configuration (120 iterations as in the sweep unless the candidate
says otherwise), then scored as in ``recipes/norate_trainer.py``: the 15 paper goals under
03-NoRateLim and 04-LDandNRL in both stages (ER, NE at 20 Hz, SR, mean |command|, the fraction of
thruster-steps the MCU limiter changed). One row per (candidate, seed) in ``OUT/rows.csv``;
resumable (rows already there are kept and skipped); each policy is kept as
``OUT/policies/CANDIDATE-seedN.pt`` (TorchScript). With ``--work DIR`` the rows and policies
accumulate there instead (a screen of many candidates outlasts a session: a rerun resumes from
DIR; delete it to start over after a code change) and ``OUT`` receives DIR's rows.csv and policies
when the command's candidates are done. Several screens may share DIR (``--processes N`` starts N
of them, say one per core with one thread each): each (candidate, seed) is claimed by one process
(``DIR/claims``; a dead process's claim is taken over), and a screen whose remaining jobs are
others' waits for their rows before it exports. Candidates (``--list``):

  baseline      train-authors-norate unchanged
  cog-walk      the CoG offset added to the current one at every reset (a random walk; defect)
  old-thrust    the older thrust lookup: command -1 read as full forward thrust (defect)
  heading       the older spawn heading in [0, pi) (defect)
  rescale       the authors' per-episode action rescaler, bounds 0.85-1.0
  as-ran        all four together (``train-authors-norate-asran``)
  200-its       the paper's 200 iterations at 4096 envs
  speed-min-0   the paper text's speed-window lower bound 0 (code: -0.05)

Drag randomization (configured in the authors' code but never applied) and the energy term on the
clipped action are what asvrl already does, so they have no row.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

BASE = "train-authors-norate"


def candidates() -> dict[str, tuple[str, int]]:
    """Registers each candidate's training condition; name -> (condition, iterations)."""
    from asvrl.spec import AuthorsCodeQuirks, get_condition, register_condition

    base = get_condition(BASE)
    q = AuthorsCodeQuirks
    no_cog = dataclasses.replace(base.randomization, cog_y_offset=(0.0, 0.0))
    variants = {
        "cog-walk": dict(randomization=no_cog, quirks=q(cog_random_walk=(-0.05, 0.05))),
        "old-thrust": dict(quirks=q(legacy_thrust_lookup=True)),
        "heading": dict(task=dataclasses.replace(base.task, spawn_heading=(0.0, 3.141592653589793))),
        "rescale": dict(quirks=q(action_rescale=(0.85, 1.0))),
        "speed-min-0": dict(task=dataclasses.replace(base.task, rewards=dataclasses.replace(base.task.rewards,
                                                                                            speed_min=0.0))),
    }  # fmt: skip
    out = {"baseline": (BASE, 120), "as-ran": ("train-authors-norate-asran", 120), "200-its": (BASE, 200)}
    for name, change in variants.items():
        cond = dataclasses.replace(base, name=f"{BASE}+{name}", description=f"{base.description}; {name}", **change)
        register_condition(cond, overwrite=True)
        out[name] = (cond.name, 120)
    return out


def _done(path: Path) -> tuple[list[dict], set]:
    if not path.exists():
        return [], set()
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return rows, {(r["candidate"], int(r["seed"])) for r in rows}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--candidates", nargs="+", default=["old-thrust", "as-ran", "rescale", "cog-walk", "heading",
                                                        "200-its", "speed-min-0"])  # fmt: skip
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="runs/norate_screen")
    ap.add_argument("--work", default=None, help="accumulate rows and policies here (resumable); copy them to --out at the end")
    ap.add_argument("--processes", type=int, default=1,
                    help="train in N processes at once (each with --threads), sharing --work (required for N > 1)")  # fmt: skip
    ap.add_argument("--no-export", action="store_true", help=argparse.SUPPRESS)  # a helper of --processes
    ap.add_argument("--list", action="store_true", help="print the candidates and exit")
    args = ap.parse_args(argv)
    if args.processes < 1 or (args.processes > 1 and args.work is None):
        ap.error("--processes must be >= 1, and --work is required for more than one")
    import torch
    from norate_trainer import score
    from time_to_policy import run_asvrl

    from asvrl.training import PPOConfig

    table = candidates()
    if args.list:
        for name, (cond, its) in table.items():
            print(f"{name:12s} {cond} ({its} iterations)")
        return
    unknown = sorted(set(args.candidates) - set(table))
    if unknown:
        raise SystemExit(f"unknown candidate(s) {unknown}; known: {sorted(table)}")
    torch.set_num_threads(args.threads)
    path = Path(args.work or args.out) / "rows.csv"
    path.parent.mkdir(parents=True, exist_ok=True)

    def train_one(name: str, seed: int) -> dict:
        cond, its = table[name]
        cfg = PPOConfig(condition=cond, iterations=its, checkpoint_every=10**6, seed=seed)
        t0 = time.perf_counter()
        trained = run_asvrl(cfg, 10**6, False, [])
        (path.parent / "policies").mkdir(exist_ok=True)
        torch.jit.save(trained["policy"], str(path.parent / "policies" / f"{name}-seed{seed}.pt"))
        row = {"candidate": name, "condition": cond, "seed": seed, "iterations": trained["iterations"],
               "train_s": round(trained["train_s"], 1), **score(trained["policy"]),
               "wall_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
        print({k: row[k] for k in ("candidate", "seed", "03_s1_ER", "03_s1_NE20", "03_s2_ER", "wall_s")}, flush=True)
        return row

    helpers = [subprocess.Popen(cmd) for cmd in helper_commands(args)]
    try:
        run_jobs([(name, seed) for name in args.candidates for seed in args.seeds], path, train_one)
    except BaseException:
        for h in helpers:
            h.terminate()
        raise
    finally:
        failed = [h.args for h in helpers if h.wait() != 0]
    if failed:
        raise SystemExit(f"a helper screen failed: {failed}")
    if args.work is not None and not args.no_export:
        _export(path.parent, Path(args.out))


def helper_commands(args: argparse.Namespace) -> list[list[str]]:
    """The ``--processes`` - 1 helper screens: the same jobs and work folder, no export of their own."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--candidates", *args.candidates,
           "--seeds", *map(str, args.seeds), "--threads", str(args.threads), "--out", str(args.out),
           "--processes", "1", "--no-export"]  # fmt: skip
    return [[*cmd, "--work", str(args.work)] for _ in range(args.processes - 1)]


def run_jobs(jobs: list[tuple[str, int]], path: Path, train_one, poll_s: float = 20.0) -> None:
    """Runs each (candidate, seed) of ``jobs`` without a row in ``path`` and not claimed by another
    live process, merging each row as it comes; returns once every job has its row."""
    while left := [j for j in jobs if j not in _done(path)[1]]:
        ran = False
        for name, seed in left:
            if not _claim(path.parent, name, seed):
                continue
            try:
                if (name, seed) not in _done(path)[1]:  # not finished by another since we looked
                    _merge(path, train_one(name, seed))
                    ran = True
            finally:
                (path.parent / "claims" / f"{name}-seed{seed}").unlink(missing_ok=True)
        if not ran:
            time.sleep(poll_s)  # the rest is another screen's: wait for its rows


def _claim(work: Path, name: str, seed: int) -> bool:
    """Takes (``name``, ``seed``) for this process; False while another live process holds it."""
    claim = work / "claims" / f"{name}-seed{seed}"
    claim.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(claim, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            try:
                text, age = claim.read_text().strip(), time.time() - claim.stat().st_mtime
            except FileNotFoundError:
                continue  # released meanwhile
            if (not text and age < 60) or (text.isdigit() and _alive(int(text))):
                return False
            claim.unlink(missing_ok=True)  # a dead process's claim: take it over
            continue
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))
        return True
    return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _export(work: Path, out: Path) -> None:
    """Copies ``work``'s rows.csv and the policies of its rows into ``out``."""
    (out / "policies").mkdir(parents=True, exist_ok=True)
    rows, _ = _done(work / "rows.csv")
    for r in rows:
        name = f"{r['candidate']}-seed{r['seed']}.pt"
        shutil.copy2(work / "policies" / name, out / "policies" / name)
    shutil.copy2(work / "rows.csv", out / "rows.csv")
    print(f"{len(rows)} rows and their policies copied to {out}", flush=True)


def _merge(path: Path, row: dict) -> tuple[list[dict], set]:
    """Appends ``row`` to the CSV on disk (re-read first: two screens may share a file; a job's
    first row is kept)."""
    rows, done = _done(path)
    if (row["candidate"], int(row["seed"])) in done:
        return rows, done
    rows.append({k: str(v) for k, v in row.items()})
    tmp = path.with_suffix(f".csv.{os.getpid()}.tmp")  # then a rename: a screen killed mid-write leaves the old file whole
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)
    return rows, done | {(row["candidate"], int(row["seed"]))}


if __name__ == "__main__":
    main()
