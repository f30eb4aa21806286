# The two commands of the README.  Both create .venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test build readme clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/activate pyproject.toml
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

## demo: install, build the FMUs and run the default scenario (the main job)
demo: $(VENV)/.installed
	$(BIN)/shippendulum build
	$(BIN)/shippendulum run scenarios/default.toml

## test: install and run the linter and the test suite
test: $(VENV)/.installed
	$(BIN)/ruff check fmu_src tests bench controllers scenarios
	$(BIN)/python -m pytest -q

## build: write the FMUs to build/
build: $(VENV)/.installed
	$(BIN)/shippendulum build

## readme: regenerate the README's interface table from the code
readme: $(VENV)/.installed
	$(BIN)/shippendulum readme

clean:
	rm -rf $(VENV) build/*.fmu out
