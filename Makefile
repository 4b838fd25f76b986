# DMF Lab — two commands do all the set-up on a fresh machine:
#   make serve   the dashboard server on http://127.0.0.1:8000 (creates .venv, installs, warms kernels)
#                another address: make serve HOST=0.0.0.0 PORT=8080 (beyond loopback `dmflab serve`
#                asks for --auth token or --insecure: docs/security.md)
#   make test    the whole test suite (creates .venv with every extra the suite needs, runs pytest)
# Also: make lint (ruff + mypy, as CI runs them), make docs (API reference), make bench (every benchmark; QUICK=1 for a short run),
#       make lock (re-resolve requirements/lock*.txt after a dependency change in pyproject.toml).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
HOST   ?= 127.0.0.1
PORT   ?= 8000
# every extra the test suite imports (server stack and library are the base dependencies)
TEST_EXTRAS := test,browser,container,dev,dask,mdf,plot,oidc,postgres
# pinned versions the suite was run with (requirements/README.md); constraints, so a dependency
# added to pyproject.toml but not yet locked still installs
LOCK   := requirements/lock.txt

.PHONY: serve test test-fast lint docs bench lock venv clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# pip's own progress bars (no --quiet): the first install downloads numpy, scipy, numba, fastapi ...
$(VENV)/.installed-server: pyproject.toml $(LOCK) | $(BIN)/activate
	$(BIN)/pip install --progress-bar on -c $(LOCK) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml $(LOCK) | $(BIN)/activate
	$(BIN)/pip install --progress-bar on -c $(LOCK) -e '.[$(TEST_EXTRAS)]'
	touch $@

venv: $(VENV)/.installed-test

serve: $(VENV)/.installed-server
	$(BIN)/dmflab serve --host $(HOST) --port $(PORT)

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q --durations=30

test-fast: $(VENV)/.installed-test
	$(BIN)/python -m pytest -q -m "not slow and not browser and not container"

# the paths checked are [tool.ruff] include / [tool.mypy] files in pyproject.toml
lint: $(VENV)/.installed-test
	$(BIN)/ruff check
	$(BIN)/ruff format --check
	$(BIN)/mypy

# the API reference from the docstrings (mkdocs + mkdocstrings, sources read statically): artifacts/site
docs: $(VENV)/.installed-test
	$(BIN)/mkdocs build -q

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/run_all.py $(if $(QUICK),--quick)

# needs the package index; resolves the project's requirements with every extra for Python 3.11,
# preferring the versions already locked (uv reads the output file's pins first)
lock: $(VENV)/.installed-test
	$(BIN)/uv pip compile pyproject.toml --all-extras --python-version 3.11 --generate-hashes --no-annotate \
	    --custom-compile-command "make lock" -o requirements/lock-hashes.txt
	$(BIN)/uv pip compile pyproject.toml --all-extras --python-version 3.11 --no-annotate \
	    --custom-compile-command "make lock" -c requirements/lock-hashes.txt -o requirements/lock.txt

clean:
	rm -rf $(VENV) artifacts .pytest_cache
