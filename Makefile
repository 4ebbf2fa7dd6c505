# One venv, one install step; `make run` and `make test` are the README's two commands.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Test processes at once (pytest-xdist): many tests wait on servers, browsers and the clock.
TEST_WORKERS ?= 2
# An index with torch's CPU builds, for a machine whose pip would otherwise take PyPI's CUDA
# build of torch (several GB): make TORCH_INDEX=https://download.pytorch.org/whl/cpu
TORCH_INDEX ?=
# The Compose Specification's JSON schema, as Debian's docker-compose ships it (no engine needed).
COMPOSE_SCHEMA := /usr/lib/python3/dist-packages/compose/config/compose_spec.json

.PHONY: install run test lint bench system-deps

# robomimic goes in without its dependencies, for the test that loads our HDF5 export with its
# dataset module: its own dependency list would pull another torch, the module needs only ours
# and h5py.
$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet torch==2.13.0 $(if $(TORCH_INDEX),--extra-index-url $(TORCH_INDEX))
	$(BIN)/pip install --quiet -e '.[test]'
	$(BIN)/pip install --quiet --no-deps robomimic==0.3.0 termcolor==3.4.0
	touch $(STAMP)

install: $(STAMP)

# Mesa's EGL for headless rendering, Chromium for the browser tests, PostgreSQL for the
# database tests (each test session starts a private server) and docker-compose for validating
# docker-compose.yml; installed only where missing (needs root; Playwright drives Debian's
# chromium, it downloads no browser).
system-deps:
	@missing=""; \
	ldconfig -p | grep -q 'libEGL.so.1' || missing="$$missing libegl1 libgl1-mesa-dri libgles2"; \
	test -x /usr/bin/chromium || missing="$$missing chromium"; \
	ls /usr/lib/postgresql/*/bin/pg_ctl >/dev/null 2>&1 || missing="$$missing postgresql"; \
	test -f $(COMPOSE_SCHEMA) || missing="$$missing docker-compose"; \
	if [ -n "$$missing" ]; then apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; fi

run: $(STAMP)
	$(BIN)/rdlnav serve --host 127.0.0.1 --port 8000

test: $(STAMP)
	$(BIN)/ruff check backend tests scripts
	MUJOCO_GL=egl $(BIN)/pytest -q -n $(TEST_WORKERS) --dist loadgroup --durations=15

lint: $(STAMP)
	$(BIN)/ruff check backend tests scripts

bench: $(STAMP)
	$(BIN)/rdlnav bench

# The LeRobot export loaded by the released lerobot, in a venv of its own beside the repository
# (lerobot brings its own torch; scripts/lerobot-venv.sh builds it once, about 8 GB): record three
# short expert episodes, relabel and exclude a few frames, export, and compare every frame.
LEROBOT_VENV ?= $(abspath $(CURDIR)/../lerobot-venv)
CHECK_LEROBOT_DIR ?= $(CURDIR)/datasets/check-lerobot

.PHONY: check-lerobot
check-lerobot: $(STAMP)
	test -f $(LEROBOT_VENV)/.installed || LEROBOT_VENV=$(LEROBOT_VENV) scripts/lerobot-venv.sh
	rm -rf $(CHECK_LEROBOT_DIR) && mkdir -p $(CHECK_LEROBOT_DIR)
	MUJOCO_GL=egl $(BIN)/rdlnav collect --world train --driver expert --noise 0.5 --steps 120 \
	  --episode-steps 40 --db $(CHECK_LEROBOT_DIR)/check.db
	$(BIN)/python scripts/check_lerobot.py edit $(CHECK_LEROBOT_DIR)/check.db
	$(BIN)/rdlnav export --format lerobot --db $(CHECK_LEROBOT_DIR)/check.db \
	  --out $(CHECK_LEROBOT_DIR)/export
	$(BIN)/python scripts/check_lerobot.py expected $(CHECK_LEROBOT_DIR)/check.db \
	  $(CHECK_LEROBOT_DIR)/expected.json
	$(LEROBOT_VENV)/bin/python scripts/check_lerobot.py verify $(CHECK_LEROBOT_DIR)/export \
	  $(CHECK_LEROBOT_DIR)/expected.json
