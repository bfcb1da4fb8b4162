# The two commands a user needs: `make demo` (the main job) and `make test`.
# Each sets everything up from scratch on a machine with Python 3.11, pip and make.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The peers the benchmarks measure against (QMCPy, Mitsuba 3): only `make bench` needs them.
BENCH_STAMP := $(VENV)/.installed-bench

.PHONY: demo test bench docs lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[dev,bench]'
	touch $(BENCH_STAMP)

demo: $(STAMP)
	$(PY) -m lowdisc.demo --out results
	$(PY) -m bdpt.experiments --quick --out results

# One pytest worker per core: Numba compiles one kernel at a time in a process, and most of
# a cold run is compiling. Tests are handed out as workers free up (worksteal).
test: $(STAMP)
	$(PY) -m ruff check lowdisc bdpt benchmarks tests docs
	$(PY) -m pytest -m "not slow" -q -n auto --dist worksteal

bench: $(BENCH_STAMP)
	$(PY) benchmarks/startup.py
	$(PY) benchmarks/generation.py
	$(PY) benchmarks/rqmc.py
	$(PY) benchmarks/discrepancy.py
	$(PY) benchmarks/render.py

docs: $(STAMP)
	$(PY) -m mkdocs build --strict

lint: $(STAMP)
	$(PY) -m ruff check lowdisc bdpt benchmarks tests docs

clean:
	rm -rf $(VENV) results site .pytest_cache
