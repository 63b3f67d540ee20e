"""`asvrl identify` as a script: `python recipes/identify.py --help` (the command lives in `asvrl/cli/identify.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("identify")
