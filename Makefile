# The two commands of the README's Quick start:
#   make run    set up everything, then run the kit's main job
#   make test   set up everything, then run the whole test suite
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed

.PHONY: run test test-fast lint bench book lessons clean

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "kit needs Python 3.11 or newer"'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,bench,book]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/kit run scenarios/divided_room.yaml

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/python -m pytest

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m 'not slow' -q

lint: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# After editing a lesson's lesson.py (or its notebook in JupyterLab): format the
# sources and bring each pair (lesson.py, lesson.ipynb) back in step.
lessons: $(STAMP)
	$(BIN)/jupytext --sync lessons/*/lesson.py
	$(BIN)/ruff format lessons
	$(BIN)/jupytext --sync lessons/*/lesson.py

# The lessons as a static HTML book (every notebook run on the reference): open
# build/book/index.html.
book: $(STAMP)
	$(BIN)/kit book --out build/book

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) runs build .pytest_cache .hypothesis
