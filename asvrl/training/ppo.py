"""PPO training with the paper's hyperparameters: the config, and a thin loop over :class:`PPO`.

The algorithm (collection, GAE, the clipped update, the adaptive-KL learning rate) is
:class:`asvrl.training.PPO`; this module holds its configuration and the loop that runs it on an
env and keeps a run directory: ``config.yaml`` (everything the run used: PPO and the full
condition, domain randomization and task), ``train_log.csv`` (rewritten atomically every
iteration), and ``checkpoint.pt`` (atomic, checksummed, the previous one kept; ``resume`` continues
exactly and refuses a different configuration).
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict
from torchrl.envs import EnvBase
from tqdm.auto import tqdm

from asvrl.checkpoint import load_checkpoint, save_checkpoint
from asvrl.envs.capture import REWARD_TERMS
from asvrl.spec.conditions import Condition, get_condition
from asvrl.spec.io import atomic_write_text, from_dict, load_yaml, save_yaml, to_dict
from asvrl.training.algorithm import PPO
from asvrl.training.config import RESUMABLE_FIELDS, PPOConfig
from asvrl.training.env_state import env_restore, env_snapshot

__all__ = ["PPOConfig", "TrainResult", "train", "LOG_COLUMNS", "RESUMABLE_FIELDS", "load_run_config"]

LOG_COLUMNS = [
    "iteration", "env_steps", "wall_s", "mean_return", "mean_step_reward", "success_rate", "success_all",
    "mean_episode_length",
    "lr", "kl", "clip_fraction", "explained_variance", "value_loss", "policy_loss", "action_std",
    "collect_s", "update_s",
    *[f"term_{k}" for k in REWARD_TERMS],
]  # fmt: skip

@dataclass
class TrainResult:
    actor: torch.nn.Module
    critic: torch.nn.Module
    log: list[dict] = field(default_factory=list)
    wall_s: float = 0.0



def run_config(cfg: PPOConfig, condition: Condition | None) -> dict[str, Any]:
    """Everything a run used, as plain data: the PPO config and the full condition (``None`` for
    a user-supplied env)."""
    return {"ppo": to_dict(cfg), "condition": condition.to_dict() if condition is not None else None}


def load_run_config(path: str | Path) -> tuple[PPOConfig, Condition | None]:
    """The ``(PPOConfig, Condition)`` of a run's ``config.yaml`` (type-checked)."""
    data = load_yaml(path)
    if not isinstance(data, dict) or "ppo" not in data:
        raise ValueError(f"{path} is not a run config (no 'ppo' section)")
    cfg = from_dict(PPOConfig, data["ppo"], f"{Path(path).name}: ppo")
    cond = Condition.from_dict(data["condition"]) if data.get("condition") is not None else None
    return cfg, cond


def _check_resumable(stored: dict, current: dict, path: Path) -> None:
    diffs = [f"ppo.{k}: {stored['ppo'].get(k)!r} -> {v!r}" for k, v in current["ppo"].items()
             if k not in RESUMABLE_FIELDS and stored["ppo"].get(k) != v]  # fmt: skip
    if stored.get("condition") != current.get("condition"):
        diffs.append("condition differs")
    if diffs:
        raise ValueError(f"cannot resume {path}: the configuration changed ({'; '.join(diffs)}); only "
                         f"{sorted(RESUMABLE_FIELDS)} may change")  # fmt: skip


def _read_log(path: Path, upto: int) -> list[dict]:
    """The rows of ``train_log.csv`` up to iteration ``upto``; a half-written last row is dropped."""
    if not path.exists():
        return []
    rows = []
    for row in csv.DictReader(io.StringIO(path.read_text())):
        try:
            rec = {k: float(row[k] if k in row or k != "success_all" else "nan") for k in LOG_COLUMNS}  # older logs
        except (KeyError, TypeError, ValueError):
            continue  # truncated by a crash mid-write
        if rec["iteration"] <= upto:
            rows.append(rec)
    return rows


def _write_log(path: Path, log: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=LOG_COLUMNS)
    w.writeheader()
    w.writerows(log)
    atomic_write_text(path, buf.getvalue())


class _Episodes:
    """Running returns and lengths per env; the finished episodes of the current iteration.

    Two success rates: ``success_rate`` over the episodes that ended in this iteration (early in
    training only the quick successes have ended: it reads 1.0 before any episode has run its
    course), and ``success_all`` over *every* episode that began in one window of ``horizon`` env
    steps ending ``horizon`` steps ago: an episode lasts at most ``horizon`` steps, so each of them
    has ended, in success or not, and none is left out (NaN until the first window has closed)."""

    def __init__(self, n: int, device, horizon: int = 600):
        self.ret, self.len = torch.zeros(n, device=device), torch.zeros(n, device=device)
        self.term_sums = {k: torch.zeros((), device=device) for k in REWARD_TERMS}
        self.finished: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = []
        self.horizon, self.step = int(horizon), 0
        self.start = torch.zeros(n, device=device)  # the env step at which each env's episode began
        self.begun: list[tuple[torch.Tensor, torch.Tensor]] = []  # (start step, success) of ended episodes

    def add(self, nxt) -> None:
        self.ret += nxt["reward"].squeeze(-1)
        self.len += 1
        self.step += 1
        if "reward_terms" in nxt.keys():
            for k in REWARD_TERMS:
                self.term_sums[k] = self.term_sums[k] + nxt["reward_terms", k].mean()
        d = nxt["done"].squeeze(-1)
        if d.any():
            # success: the success term fired (a first-approach miss also terminates, without it)
            won = nxt["reward_terms", "success"].squeeze(-1) > 0 if "reward_terms" in nxt.keys() else nxt["terminated"].squeeze(-1)
            self.finished.append((self.ret[d], self.len[d], won[d].float()))
            self.begun.append((self.start[d], won[d].float()))
            self.start = torch.where(d, torch.full_like(self.start, float(self.step)), self.start)
            self.ret = torch.where(d, torch.zeros_like(self.ret), self.ret)
            self.len = torch.where(d, torch.zeros_like(self.len), self.len)

    def row(self, steps: int) -> dict[str, float]:
        """Iteration statistics; resets the per-iteration sums."""
        cat = [torch.cat(x) for x in zip(*self.finished)] if self.finished else None
        out = {"mean_return": float(cat[0].mean()) if cat else math.nan,
               "mean_episode_length": float(cat[1].mean()) if cat else math.nan,
               "success_rate": float(cat[2].mean()) if cat else math.nan,
               **{f"term_{k}": float(v) / steps for k, v in self.term_sums.items()}}  # fmt: skip
        out["success_all"] = self._success_all()
        self.term_sums = {k: torch.zeros_like(v) for k, v in self.term_sums.items()}
        self.finished = []
        return out

    def _success_all(self) -> float:
        hi = self.step - self.horizon  # every episode that began before this step has ended
        lo = hi - self.horizon
        if hi <= 0 or not self.begun:
            return math.nan
        start, won = (torch.cat(x) for x in zip(*self.begun))
        keep = start >= lo
        self.begun = [(start[keep], won[keep])]  # later windows start later
        window = keep & (start < hi)
        return float(won[window].mean()) if bool(window.any()) else math.nan

    def state(self) -> dict:
        start, won = (torch.cat(x) for x in zip(*self.begun)) if self.begun else (torch.zeros(0), torch.zeros(0))
        return {"ep_ret": self.ret, "ep_len": self.len, "ep_start": self.start, "ep_step": self.step,
                "ep_begun": (start, won)}  # fmt: skip

    def load(self, ck: dict, device) -> None:
        self.ret, self.len = ck["ep_ret"].to(device), ck["ep_len"].to(device)
        if "ep_start" in ck:  # checkpoints from before success_all: its first window restarts
            self.start, self.step = ck["ep_start"].to(device), int(ck["ep_step"])
            self.begun = [tuple(x.to(device) for x in ck["ep_begun"])]


def _start(run: Path | None, config: dict, resume: bool, algo: PPO, env: EnvBase, eps: _Episodes):
    """Prepares the run directory; on ``resume`` restores everything. Returns (start_it, wall0, log, td)."""
    td = env.reset()
    if run is None:
        return 0, 0.0, [], td
    run.mkdir(parents=True, exist_ok=True)
    if not resume:
        save_yaml(config, run / "config.yaml")
        _write_log(run / "train_log.csv", [])
        return 0, 0.0, [], td
    ck = load_checkpoint(run / "checkpoint.pt", map_location=algo.device)
    _check_resumable(ck["run_config"], config, run / "checkpoint.pt")
    algo.load_state_dict(ck["algorithm"])
    env_restore(env, ck["env"])
    td = TensorDict.from_dict(ck["td"], batch_size=env.batch_size, device=algo.device)
    eps.load(ck, algo.device)
    torch.set_rng_state(ck["torch_rng"])
    save_yaml(config, run / "config.yaml")  # the resumed run's own iterations / threads
    log = _read_log(run / "train_log.csv", ck["iteration"])
    _write_log(run / "train_log.csv", log)
    return ck["iteration"], ck["wall_s"], log, td


def _checkpoint(run: Path, algo: PPO, it: int, wall: float, env, td, eps: _Episodes, config: dict) -> None:
    save_checkpoint({"algorithm": algo.state_dict(), "actor": algo.actor.state_dict(), "actor_spec": algo.actor.spec,
                     "iteration": it, "wall_s": wall, "env": env_snapshot(env), "td": td.to_dict(),
                     **eps.state(), "torch_rng": torch.get_rng_state(),
                     "run_config": config}, run / "checkpoint.pt")  # fmt: skip


def train(
    cfg: PPOConfig,
    env: EnvBase | None = None,
    run_dir: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    callback: Callable[[int, dict, torch.nn.Module], None] | None = None,
    condition: Condition | None = None,
) -> TrainResult:
    """Trains a capture policy; returns the actor, critic and the per-iteration log.

    Args:
        cfg: hyperparameters.
        env: your own env stack (batched, emitting ``observation`` [N, D]: 8, or more with appended features); by default
            ``make_env(condition or cfg.condition, cfg.num_envs, cfg.device, cfg.seed)``.
        run_dir: where ``config.yaml``, ``train_log.csv`` and ``checkpoint.pt`` go (nothing written
            when ``None``).
        resume: continue exactly from ``run_dir/checkpoint.pt`` (the configuration must match).
        progress: show a tqdm bar with the live return and success rate.
        callback: called as ``callback(iteration, log_row, actor)`` after every iteration; its time is
            excluded from the logged ``wall_s``; returning ``True`` ends the training there (the
            checkpoint then saved at that iteration).
        condition: a :class:`Condition` object to train on instead of the registered ``cfg.condition``.
    """
    from asvrl.transforms import make_env  # training sits above transforms

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    cond = None if env is not None else (condition if condition is not None else get_condition(cfg.condition))
    env = env if env is not None else make_env(cond, num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed)
    horizon = getattr(getattr(getattr(env, "base_env", env), "task", None), "max_steps", 600)
    obs_dim = int(env.observation_spec["observation"].shape[-1])  # 8, or 8 + beams with a range sensor
    algo, eps = PPO.from_config(cfg, obs_dim=obs_dim), _Episodes(env.batch_size[0], torch.device(cfg.device), horizon)
    run, config = (Path(run_dir) if run_dir is not None else None), run_config(cfg, cond)
    start_it, wall0, log, td = _start(run, config, resume, algo, env, eps)
    t_start = time.perf_counter() - wall0
    bar = tqdm(range(start_it, cfg.iterations), disable=not progress, desc="PPO", initial=start_it, total=cfg.iterations)
    for it in bar:
        t_iter = time.perf_counter()
        with torch.no_grad():
            for _ in range(cfg.steps_per_env):
                td["action"] = algo.act(td["observation"])
                full, td = env.step_and_maybe_reset(td)
                algo.process_env_step(full["next"], td["observation"])
                eps.add(full["next"])
        algo.compute_returns()
        t_collect = time.perf_counter() - t_iter
        stats = algo.update()
        row = {"iteration": it + 1, "env_steps": (it + 1) * env.batch_size[0] * cfg.steps_per_env,
               "wall_s": time.perf_counter() - t_start, **eps.row(cfg.steps_per_env), **stats, "lr": algo.lr,
               "action_std": float(algo.actor.log_std.detach().exp().mean()), "collect_s": t_collect,
               "update_s": time.perf_counter() - t_iter - t_collect}  # fmt: skip
        log.append({k: row[k] for k in LOG_COLUMNS})
        bar.set_postfix(ret=f"{row['mean_return']:.2f}", succ=f"{row['success_all']:.2f}")  # every episode
        if run is not None:
            _write_log(run / "train_log.csv", log)
            if (it + 1) % cfg.checkpoint_every == 0 or it + 1 == cfg.iterations:
                _checkpoint(run, algo, it + 1, row["wall_s"], env, td, eps, config)
        if callback is not None:
            t_cb = time.perf_counter()
            stop = callback(it + 1, log[-1], algo.actor)
            t_start += time.perf_counter() - t_cb  # evaluation callbacks do not count as training time
            if stop is True:  # the callback ends the run here (e.g. a benchmark's policy is solved, an early stop)
                if run is not None and (it + 1) % cfg.checkpoint_every != 0:  # the run folder ends where training did
                    _checkpoint(run, algo, it + 1, row["wall_s"], env, td, eps, config)
                break
    bar.close()
    return TrainResult(algo.actor, algo.critic, log, time.perf_counter() - t_start)
