"""`asvrl ablation` as a script: `python recipes/ablation.py --help` (the command lives in `asvrl/cli/ablation.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("ablation")
