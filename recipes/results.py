"""``python recipes/results.py``: the results pipeline's entry point (:mod:`pipeline.results`; see
its docstring and ``--help``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: the pipeline package

from pipeline.results import main  # noqa: E402

if __name__ == "__main__":
    main()
