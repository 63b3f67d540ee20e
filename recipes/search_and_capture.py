"""`asvrl mission` as a script: `python recipes/search_and_capture.py --help` (the command lives in `asvrl/cli/mission.py`)."""

from asvrl.cli import command_main

if __name__ == "__main__":
    command_main("mission")
