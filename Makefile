# One command each, from a fresh clone: `make demo` (the main job) and `make test` (every test).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.irb140-installed

.PHONY: setup demo test unit lessons lab bench clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

demo: setup
	$(PY) -m irb140 demo

test: unit lessons

unit: setup
	$(PY) -m pytest -q tests

lessons: setup
	$(PY) -m pytest -q --nbval notebooks --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider

lab: setup
	$(VENV)/bin/jupyter lab --ip=127.0.0.1 notebooks

bench: setup
	$(PY) -m irb140 bench all

clean:
	rm -rf $(VENV) results .pytest_cache
