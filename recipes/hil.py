"""`asvrl hil` as a script: `python recipes/hil.py --help` (the command lives in `asvrl/cli/hil.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("hil")
