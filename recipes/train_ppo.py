"""`asvrl train` as a script: `python recipes/train_ppo.py --help` (the command lives in `asvrl/cli/train.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("train")
