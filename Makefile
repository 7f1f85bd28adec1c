# Two commands for a newcomer: `make demo` and `make test`. Each sets itself up on a fresh
# machine: a virtual environment, the package with its test extras, and graphviz's `dot`.

VENV   ?= .venv
PYTHON ?= python3
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.mcaframe-installed
ROBOT_STAMP := $(VENV)/.mcaframe-robot-installed

.PHONY: demo test lint docs bench-deps system-deps net-deps js-deps clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

# The demo needs the robot only (pinocchio, python-can), not the test tools.
$(ROBOT_STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[robot]'
	touch $@

# $(call apt_program,PROGRAM,PACKAGE,WHAT FOR,WITHOUT IT): PACKAGE from apt-get as root when
# PROGRAM is missing; otherwise a note of what goes without it
define apt_program
	@if command -v $(1) >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing $(2) ($(3)) with apt-get"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(2) >/dev/null; \
	else echo "note: '$(1)' not found: $(4) (install $(2))"; fi
endef

system-deps:
	$(call apt_program,dot,graphviz,structure graphs,structure graphs will be written as .dot)

# The parts tests put two parts on two hosts: network namespaces joined by a veth pair (root).
net-deps:
	$(call apt_program,ip,iproute2,network namespaces for the parts tests,the two-host parts test will fail)

# Foxglove's own TypeScript readers and protocol client, which the tests use to check that
# Foxglove opens our logs and talks to our live server. Node.js comes from apt-get as root.
JS_STAMP := tests/js/node_modules/.installed

$(JS_STAMP): tests/js/package.json tests/js/package-lock.json
	@if ! command -v npm >/dev/null 2>&1; then \
		if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
			echo "installing Node.js (for Foxglove's readers in the tests) with apt-get"; \
			apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm >/dev/null; \
		else echo "error: the tests need Node.js and npm (Foxglove's readers); install them" >&2; exit 1; fi; \
	fi
	npm ci --prefix tests/js --no-audit --no-fund --ignore-scripts --loglevel=error
	touch $@

js-deps: $(JS_STAMP)

demo: $(ROBOT_STAMP) system-deps
	$(VENV)/bin/mcaframe demo --out out

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

# The API reference from the docstrings into build/docs; any warning fails it.
docs: $(STAMP)
	$(PY) -m mkdocs build --strict --quiet

test: lint docs system-deps net-deps js-deps
	$(PY) -m pytest

bench-deps: $(STAMP)
	$(PY) -m pip install -q -e '.[test,bench]'

clean:
	rm -rf $(VENV) out build .pytest_cache .ruff_cache .hypothesis
