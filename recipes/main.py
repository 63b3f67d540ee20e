"""`asvrl reproduce` as a script: `python recipes/main.py --help` (the command lives in `asvrl/cli/reproduce.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("reproduce")
