# The quick start: `make demo` and `make test` set up .venv from pyproject.toml on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint format bench clean chromium

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	$(BIN)/python -m sitl.precompile
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/swerve demo

# The HTML report's browser test loads the page in Chromium (Debian's package): installed on
# first use (as root, through apt), quietly, and a clear stop if that cannot be done.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	    >/dev/null 2>&1 && command -v chromium >/dev/null 2>&1; } || { \
	  echo "make test: cannot install chromium (apt-get install chromium, as root)," \
	    "which the HTML report's browser test needs" >&2; exit 1; }

test: $(STAMP) chromium
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pytest

lint: $(STAMP)
	$(BIN)/ruff check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) .pytest_cache
