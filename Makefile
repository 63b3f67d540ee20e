# The two commands of the README. Each creates .venv on first use (torch from the local CPU wheel).
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed-stamp

.PHONY: demo test bench results clean

$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -c constraints.txt torch==2.13.0
	$(VENV)/bin/pip install -q -c constraints.txt -e ".[dev,distributed,onnx,ros,mavlink,sb3,bench]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/python -m asvrl reproduce

test: $(STAMP)
	$(VENV)/bin/python -m pytest -n 2

results: $(STAMP)
	$(VENV)/bin/python recipes/reproduce.py

bench: $(STAMP)
	$(VENV)/bin/python benchmarks/env_throughput.py

clean:
	rm -rf $(VENV) runs
