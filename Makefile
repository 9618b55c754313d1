# The two commands of the README. Both do all the set-up first (scripts/setup.sh).
VENV ?= .venv
PY := $(VENV)/bin/python
SNAKEGP := $(VENV)/bin/snakegp

.PHONY: setup demo test lint docs bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(SNAKEGP) simulate --serpenoid 0.5,0.25,0.31416,0.7,1.5708
	$(SNAKEGP) evolve --config experiments/quick.yaml --out runs/quick --force
	$(SNAKEGP) report --from runs/quick --html

test:
	@bash scripts/setup.sh --test
	$(PY) -m pytest -q

lint: setup
	$(VENV)/bin/ruff check snakebot cli tests benchmarks
	$(VENV)/bin/ruff format --check snakebot cli tests benchmarks
	$(VENV)/bin/mypy snakebot cli
	$(VENV)/bin/lint-imports --no-cache

# The API reference of the library (not the CLI), from its docstrings (reStructuredText,
# rendered by pdoc): build/docs/snakebot.html. A warning is an error (scripts/api_docs.py);
# tests/test_api_reference.py builds it the same way.
docs: setup
	rm -rf build/docs
	$(PY) scripts/api_docs.py build/docs

bench: setup
	$(SNAKEGP) bench

clean:
	rm -rf build $(VENV) .pytest_cache
