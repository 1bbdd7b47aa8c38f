# rgtops: the two commands of the README, each doing its own set-up.
#   make demo   — install (uv, locked) and run the demo mission
#   make test   — install (uv, locked, with test tools) and run the whole test suite
SHELL := /bin/bash
export UV_PYTHON_DOWNLOADS := never
PY ?= python3
UV := $(PY) -m uv

.venv/.synced: pyproject.toml uv.lock
	@$(PY) -m uv --version >/dev/null 2>&1 || $(PY) -m pip install --quiet --disable-pip-version-check uv
	$(UV) sync --locked --compile-bytecode --python $$($(PY) -c 'import sys; print(sys.executable)')
	@touch $@

# Bytecode of the project's own modules, written once: where PYTHONDONTWRITEBYTECODE is set (this
# machine sets it) every process otherwise compiles every module it imports again (~5 s per CLI process
# with the dependencies; --compile-bytecode above covers those). Up-to-date files are skipped.
bytecode: .venv/.synced
	@.venv/bin/python -m compileall -q -j 0 pipeline ops products schemas dags bench tests >/dev/null

.PHONY: demo test bench browser bytecode
demo: .venv/.synced bytecode
	.venv/bin/rgtops demo

# Under CI=true (true/1/yes, as tests/ci.py) a Chromium that cannot be installed stops the run: the
# browser checks must not vanish from a CI run (locally they skip, and say so).
browser:
	@command -v chromium >/dev/null 2>&1 || { command -v apt-get >/dev/null 2>&1 && \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	  || { case "$${CI,,}" in true|1|yes) \
	         echo "rgtops: error: CI=true and chromium could not be installed: the browser checks cannot run" >&2; \
	         exit 1;; esac; \
	       echo "chromium not installed: the browser checks will be skipped"; }; }

test: .venv/.synced bytecode browser
	.venv/bin/python -m pytest -n 2 --dist loadgroup -q

bench: .venv/.synced bytecode
	.venv/bin/python -m bench $(ARGS)
