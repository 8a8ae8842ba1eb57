# trackvib: two commands from a fresh clone.
#   make run   - install into .venv, migrate the database, serve on 127.0.0.1:8000
#   make test  - install test needs into .venv and run every test
#   make test-fast - the quick loop: no slow, browser or end-to-end (real server) tests
#   make lint  - ruff, ESLint and Prettier --check (npm ci into node_modules/); make format
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
# ESLint and Prettier, exact versions from package-lock.json (npm ci), like the venv
NODE_BIN := node_modules/.bin
NPM_STAMP := node_modules/.installed

# Some machines set PYTHONDONTWRITEBYTECODE. Without bytecode every process compiles the package
# again and pytest rewrites every test module's asserts on each run (collection 16 s instead of
# 5.5 s per pytest process), so the recipes run without it.
unexport PYTHONDONTWRITEBYTECODE

.PHONY: run test test-fast lint format bench bench-cost bench-study install clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Each install also fills numba's on-disk cache (`trackvib warmup`), so the first job after a
# fresh install does not spend ~10 s compiling.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	$(BIN)/trackvib warmup
	touch $@

$(TEST_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e ".[test]"
	$(BIN)/trackvib warmup
	touch $@ $(STAMP)

$(NPM_STAMP): package.json package-lock.json
	npm ci --no-audit --no-fund --loglevel=error
	touch $@

install: $(STAMP)

run: $(STAMP)
	mkdir -p data
	$(BIN)/trackvib migrate
	$(BIN)/trackvib serve --host 127.0.0.1 --port 8000

test: $(TEST_STAMP) lint
	$(BIN)/python -m pytest

# markers: pyproject.toml [tool.pytest.ini_options]; assigned in tests/conftest.py. Two
# pytest-xdist workers (one per core): each has its own temporary directories and template
# database, and the fast set starts no server (`make test` stays in one process).
test-fast: $(TEST_STAMP) lint
	$(BIN)/python -m pytest -q -n 2 -m "not slow and not browser and not e2e"

# ESLint: eslint.config.js (80-line function cap, 120 columns); Prettier: .prettierrc.json.
# Both keep a cache in .lint-cache/ (a file is checked again only once it or the config changed).
lint: $(TEST_STAMP) $(NPM_STAMP)
	$(BIN)/ruff check backend tests bench migrations
	mkdir -p .lint-cache
	$(NODE_BIN)/eslint --cache --cache-location .lint-cache/eslint frontend
	$(NODE_BIN)/prettier --cache --cache-location .lint-cache/prettier --check frontend

format: $(NPM_STAMP)
	$(NODE_BIN)/prettier --write frontend

bench: $(STAMP)
	$(BIN)/python bench/solver_bench.py

bench-cost: $(STAMP)
	$(BIN)/python bench/cost_check.py

bench-study: $(STAMP)
	$(BIN)/python bench/study_bench.py

clean:
	rm -rf $(VENV) node_modules data tests/artifacts
