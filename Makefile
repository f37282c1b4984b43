# adaptctl — developer entry points.  Everything runs inside ./.venv.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-test
DEMO_STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.installed-docs
SPHINXOPTS ?= -W --keep-going

.PHONY: demo test test-all lint bench clean docs docs-clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(DEMO_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@ $(DEMO_STAMP)

$(DOCS_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $@ $(DEMO_STAMP)

demo: $(DEMO_STAMP)
	@ADAPTCTL_ENGINE=$${ADAPTCTL_ENGINE:-auto} $(BIN)/adaptctl report report; status=$$?; \
	echo "Report written to $(CURDIR)/report/index.html"; exit $$status

test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "not slow and not browser"

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

lint: $(STAMP)
	$(BIN)/ruff check .

docs: $(DOCS_STAMP)
	MPLBACKEND=Agg $(BIN)/python -m sphinx -b html $(SPHINXOPTS) docs docs/_build/html
	@echo "Documentation written to $(CURDIR)/docs/_build/html/index.html"

docs-clean:
	rm -rf docs/_build docs/api docs/gallery docs/sg_execution_times.rst

bench: $(DEMO_STAMP)
	for f in benchmarks/*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) report .pytest_cache .hypothesis build *.egg-info
