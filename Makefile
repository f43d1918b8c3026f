# The two commands a newcomer needs: `make demo` and `make test`.
# Both install whatever is missing first (apt packages, .venv, bundled models).

VENV := .venv
BIN := $(VENV)/bin
PYTEST_ARGS ?=

.PHONY: setup demo test lint typecheck pytest clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(BIN)/botson demo

test: setup lint typecheck pytest

lint:
	$(BIN)/ruff check botson tests

typecheck:
	$(BIN)/mypy botson

pytest:
	$(BIN)/python -m pytest $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) firmware/build-* .pytest_cache .mypy_cache .ruff_cache
