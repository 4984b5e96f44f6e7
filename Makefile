PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e ".[plot,test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/fleetplan plan examples/scenarios/paper.yaml --out out/paper.json --plots out --csv out/paper.csv
	$(BIN)/fleetplan verify examples/scenarios/paper.yaml out/paper.json
	$(BIN)/fleetplan animate examples/scenarios/paper.yaml out/paper.json -o out/paper.gif

test: $(STAMP) lint
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_paper.py

clean:
	rm -rf out .pytest_cache
