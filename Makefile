# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast fuzz bench bench-run clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all,test,bench]'
	$(BIN)/momaslope warm-up
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/momaslope check-model pioneer3dx-powercube4 --slope 30
	$(BIN)/momaslope run paper --out runs/paper --animate

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

# Everything but the tests marked slow (compilation in a subprocess, clusters, browsers, signals, long runs).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q -m "not slow"

# Many more generated bad inputs than CI runs (FUZZ_EXAMPLES per property test; README "Bad input, limits, interruptions").
FUZZ_EXAMPLES ?= 1000
fuzz: $(STAMP)
	MOMASLOPE_FUZZ_PROFILE=fuzz MOMASLOPE_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest -n 2 -q tests/fuzz

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_model.py
	$(BIN)/python benchmarks/bench_compiled.py
	$(BIN)/python benchmarks/bench_nfs.py

bench-run: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) build src/*.egg-info
