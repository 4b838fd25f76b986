# DMF Lab — two commands do all the set-up on a fresh machine:
#   make serve   the dashboard server on http://127.0.0.1:8000 (creates .venv, installs, warms kernels)
#   make test    the whole test suite (creates .venv with the test extras, runs pytest)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
HOST   ?= 127.0.0.1
PORT   ?= 8000

.PHONY: serve test test-fast bench venv clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.installed-server: pyproject.toml | $(BIN)/activate
	$(BIN)/pip install --quiet -e '.[server]'
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/activate
	$(BIN)/pip install --quiet -e '.[server,test,dask,mdf,plot,oidc,postgres]'
	touch $@

venv: $(VENV)/.installed-test

serve: $(VENV)/.installed-server
	$(BIN)/dmflab serve --host $(HOST) --port $(PORT)

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q --durations=30

test-fast: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q -m "not slow and not browser and not container"

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) artifacts .pytest_cache
