# sewnb — two commands on a fresh machine: `make tutorial` and `make test`.
# Each sets itself up: creates .venv if missing, installs the pinned CPU torch first
# (torch==2.13.0 is the build on local disk; an open requirement would pull a CUDA build),
# then the package with its extras.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
TORCH  ?= torch==2.13.0
MODE   ?= quick
STAMP  := $(VENV)/.sewnb-installed
NBTIMEOUT ?= 900

.PHONY: setup tutorial test test-unit test-notebooks hygiene lint lab clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q "$(TORCH)"
	$(BIN)/python -m pip install -q -e ".[notebooks,test]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3" >/dev/null
	touch $(STAMP)

## make tutorial [MODE=full]: execute every notebook into build/notebooks (ipynb + HTML) and summarise
tutorial: $(STAMP)
	$(BIN)/python -m sewnb tutorial --mode $(MODE) --out build/notebooks --json build/notebooks/summary.json

## make test: notebook hygiene, lint, unit tests, then every notebook executed by nbval in quick mode
test: $(STAMP) hygiene lint test-unit test-notebooks

hygiene: $(STAMP)
	$(BIN)/python -m pytest -q -p no:cacheprovider tests/test_notebook_hygiene.py

## make lint: ruff with the settings in pyproject.toml [tool.ruff]
lint: $(STAMP)
	$(BIN)/ruff check sewnb tests benchmarks tools

test-unit: $(STAMP)
	SEWNB_THREADS=$${SEWNB_THREADS:-2} $(BIN)/python -m pytest -q -p no:cacheprovider --timeout=900 tests --ignore=tests/test_notebook_hygiene.py

# pytest exits 5 when it collects nothing (no notebooks yet): that is not a failure here.
test-notebooks: $(STAMP)
	SEWNB_MODE=quick SEWNB_SOLUTIONS=1 $(BIN)/python -m pytest -q -p no:cacheprovider --nbval-lax --nbval-current-env \
		--nbval-cell-timeout=$(NBTIMEOUT) notebooks/ ; rc=$$?; [ $$rc -eq 0 ] || [ $$rc -eq 5 ] || exit $$rc

## make lab: JupyterLab on notebooks/
lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/

clean:
	rm -rf build .cache .pytest_cache
