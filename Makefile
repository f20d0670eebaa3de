# Ringwhirl: two commands on a fresh machine.
#   make run   - install everything, start Redis (if none), a worker and the API, run the demo
#   make test  - install everything (incl. Chromium), start the services the tests need, run pytest
SHELL := /bin/bash
PY    := .venv/bin/python
PIP   := .venv/bin/pip
# gmsh's PyPI wheel links X11/OpenGL libraries (docs/structure.md, "System packages").
APT_GMSH_LIBS := libglu1-mesa libgl1 libglx0 libopengl0 libglvnd0 libxrender1 libxcursor1 \
                 libxfixes3 libxext6 libxft2 libfontconfig1 libfreetype6 libxinerama1 libx11-6 \
                 libxcb1 libgomp1
APT_PACKAGES_RUN  := redis-server $(APT_GMSH_LIBS)
APT_PACKAGES_TEST := redis-server chromium docker-compose $(APT_GMSH_LIBS)
export NUMBA_CACHE_DIR ?= $(CURDIR)/var/numba_cache

.PHONY: run stop test install apt-run apt-test npm services-test lint bench

run: apt-run install npm
	$(PY) -m backend.devstack up --demo

stop:
	$(PY) -m backend.devstack down

test: apt-test install npm services-test
	.ci/pytest.sh

install: .venv/.installed
.venv/.installed: pyproject.toml constraints.txt
	test -x $(PY) || python3 -m venv .venv
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet -c constraints.txt -e ".[dev]"
	touch $@

npm: frontend/node_modules/.installed
frontend/node_modules/.installed: frontend/package.json
	cd frontend && if [ -f package-lock.json ]; then npm ci --no-audit --no-fund; else npm install --no-audit --no-fund; fi
	touch $@

apt-run:
	@.ci/apt-ensure.sh $(APT_PACKAGES_RUN)

apt-test:
	@.ci/apt-ensure.sh $(APT_PACKAGES_TEST)

services-test:
	@.ci/services.sh

lint:
	.venv/bin/ruff check .
	.venv/bin/mypy

bench:
	$(PY) bench/quick_runup.py
