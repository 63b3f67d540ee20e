"""`asvrl sweep` as a script: `python recipes/sweep.py --help` (the command lives in `asvrl/cli/sweep.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("sweep")
