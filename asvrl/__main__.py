"""``python -m asvrl ...``: the command line (:mod:`asvrl.cli`)."""

from asvrl.cli import main

if __name__ == "__main__":
    main()
