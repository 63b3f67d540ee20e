"""The results pipeline: what makes RESULTS.md and the README's result lines from data.

- :mod:`pipeline.sections`: the registry of sections (the commands that write each data file
  under ``docs/``, the code the data depend on, seeds, cost);
- :mod:`pipeline.reproduce`: runs sections from nothing, resumably, with provenance
  (``python recipes/reproduce.py``, ``make results``);
- :mod:`pipeline.results` and the renderers (:mod:`pipeline.tables` and the per-study modules):
  turn the data files into the generated blocks of RESULTS.md and README.md
  (``python recipes/results.py --write`` / ``--check``).

It sits beside the library, not in it: ``asvrl`` never imports it. Its tests are ``tests/pipeline``.
The studies the sections run are the scripts under ``recipes/``.
"""
