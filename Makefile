# The two commands of the README (make demo, make test) and the edit loop (make test-fast).
# Each runs scripts/setup.sh first, which installs whatever is missing (Debian packages,
# .venv, the project) and returns at once when nothing is.
VENV := .venv
OUT ?= results/

DIST ?= trixie

.PHONY: demo test test-fast setup bench clean test-debian lint

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV)/bin/fem-granular reproduce --out $(OUT)

# The layering (import-linter's contracts in pyproject.toml), then the whole suite: on the
# complex PETSc build, then tests/layer (the (X, Y) layer, dolfinx_mpc) on the real one.
test: setup lint
	$(VENV)/bin/python -m pytest -q
	FEM_GRANULAR_SCALAR=real $(VENV)/bin/python -m pytest -q tests/layer

# The edit loop: consistency and contract tests on this release, the slow ones left out.
FAST := -m "(consistency or contract) and not slow"
test-fast: setup lint
	$(VENV)/bin/python -m pytest -q $(FAST)
	FEM_GRANULAR_SCALAR=real $(VENV)/bin/python -m pytest -q $(FAST) tests/layer

lint:
	$(VENV)/bin/lint-imports --no-cache

bench: setup
	$(VENV)/bin/python -m benchmarks.run_all

# The suite on another Debian release in a chroot (built once with debootstrap, then reused):
# make test-debian DIST=trixie | DIST=sid. Needs root.
test-debian:
	@bash scripts/test-debian.sh $(DIST) test

clean:
	rm -rf results .pytest_cache
