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

system-deps:
	@if command -v dot >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing graphviz (dot) with apt-get"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null; \
	else echo "note: 'dot' not found; structure graphs will be written as .dot (install graphviz)"; fi

# The parts tests put two parts on two hosts: network namespaces joined by a veth pair (root).
net-deps:
	@if command -v ip >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing iproute2 (ip netns, for the parts tests) with apt-get"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iproute2 >/dev/null; \
	else echo "note: 'ip' not found; the two-host parts test will fail (install iproute2)"; fi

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
