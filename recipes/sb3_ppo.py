"""Stable-Baselines3's PPO on the gymnasium env of a disturbed condition, then the 15 paper goals.

    python recipes/sb3_ppo.py --condition train --total-steps 1500000 --out runs/sb3   # the paper's DR
    python recipes/sb3_ppo.py --condition 07-ThrLoE50 --total-steps 300000 --out runs/sb3_loe

SB3 steps ``--num-envs`` single envs in one process (``DummyVecEnv``: each the plain-Python fast
path, key for key the torch stack), the rsl_rl-like network (64 x 64 ELU, both heads). Every
``--eval-every`` steps the deterministic policy runs 100 episodes of the same condition; the
training success rate is over every episode that ended. At the end the model is saved
(``OUT/model.zip``) and run on the 15 paper goals in stage 1 through ``SB3Controller``, the same
adapter that brings any SB3 policy into this library's evaluation. Writes ``OUT/progress.csv``
and ``OUT/summary.json``. Needs the ``sb3`` extra.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

ENV_ID = "asvrl/KingfisherCapture-v0"


def evaluate(model, condition: str, episodes: int = 100) -> float:
    """The deterministic policy's success rate over ``episodes`` seeded episodes of the condition."""
    import gymnasium as gym

    env = gym.make(ENV_ID, condition=condition)
    wins = 0
    for ep in range(episodes):
        obs, _ = env.reset(seed=10_000 + ep)
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                wins += info["reward_success"] > 0
                break
    return wins / episodes


def progress_callback(condition: str, eval_every: int):
    """SB3 callback: the training success over every ended episode, and an evaluation every
    ``eval_every`` env steps (timed apart from training)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rows, self.ended, self.won, self.next_eval, self.train_s, self.t = [], 0, 0, eval_every, 0.0, None

        def _on_training_start(self):
            self.t = time.perf_counter()

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    self.ended += 1
                    self.won += info.get("reward_success", 0.0) > 0
            if self.num_timesteps >= self.next_eval:
                self.train_s += time.perf_counter() - self.t
                sr = evaluate(self.model, condition)
                self.rows.append({"env_steps": self.num_timesteps, "train_s": round(self.train_s, 1),
                                  "training_success": round(self.won / max(self.ended, 1), 3), "eval_success": sr})  # fmt: skip
                print(self.rows[-1], flush=True)
                self.ended = self.won = 0
                self.next_eval += eval_every
                self.t = time.perf_counter()  # the evaluation is not training time
            return True

    return Progress()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--condition", default="train", help="any registered condition (default: the paper's DR)")
    ap.add_argument("--total-steps", type=int, default=1_500_000)
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--eval-every", type=int, default=250_000, help="env steps between evaluations")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="runs/sb3")
    args = ap.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError as e:
        raise SystemExit("this recipe needs Stable-Baselines3: pip install -e '.[sb3]'") from e
    import numpy as np
    import torch

    import asvrl  # noqa: F401  (registers the ids)
    from asvrl.deploy import ObservationMap, SB3Controller
    from asvrl.evaluation import paper_goals, run_stage1

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = make_vec_env(ENV_ID, n_envs=args.num_envs, seed=args.seed, env_kwargs={"condition": args.condition})
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=1024, n_epochs=5, learning_rate=1e-3, gamma=0.99,
                gae_lambda=0.95, ent_coef=0.0, seed=args.seed, device="cpu", verbose=0,
                policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}, "activation_fn": torch.nn.ELU})  # fmt: skip
    cb = progress_callback(args.condition, args.eval_every)
    model.learn(total_timesteps=args.total_steps, callback=cb)
    model.save(out / "model.zip")
    ctrl = SB3Controller(out / "model.zip", ObservationMap(), activation="ELU")
    m = run_stage1(ctrl, "01-Ideal", paper_goals()).metrics
    summary = {"condition": args.condition, "total_steps": args.total_steps, "num_envs": args.num_envs,
               "train_s": cb.rows[-1]["train_s"] if cb.rows else None, "final_eval_success": evaluate(model, args.condition),
               "paper_goals_stage1": int(m["SR"].sum()), "seed": args.seed,
               "stage1_01_ideal": {k: round(float(np.nanmean(m[k].numpy())), 4) for k in ("NT", "NE_20Hz", "ER", "SR")}}  # fmt: skip
    if cb.rows:
        with (out / "progress.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(cb.rows[0]))
            w.writeheader()
            w.writerows(cb.rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
