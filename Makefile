# One venv, one install step; `make run` and `make test` are the README's two commands.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint bench system-deps

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# Mesa's EGL for headless rendering; installed only where missing (needs root).
system-deps:
	@if ! ldconfig -p | grep -q 'libEGL.so.1'; then \
	  apt-get update -qq && apt-get install -y -qq libegl1 libgl1-mesa-dri libgles2; fi

run: $(STAMP)
	$(BIN)/rdlnav run --world test --driver expert --steps 1800 --seed 0

test: $(STAMP)
	$(BIN)/ruff check backend tests
	MUJOCO_GL=egl $(BIN)/pytest -q

lint: $(STAMP)
	$(BIN)/ruff check backend tests

bench: $(STAMP)
	$(BIN)/rdlnav bench
