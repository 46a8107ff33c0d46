# The two commands of the README. Both run scripts/setup.sh first, which installs whatever
# is missing (Debian packages, .venv, the project) and returns at once when nothing is.
VENV := .venv
OUT ?= results/

DIST ?= trixie

.PHONY: demo test setup bench clean test-debian

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV)/bin/fem-granular reproduce --out $(OUT)

test: setup
	$(VENV)/bin/python -m pytest -q

bench: setup
	$(VENV)/bin/python benchmarks/run_all.py

# The suite on another Debian release in a chroot (built once with debootstrap, then reused):
# make test-debian DIST=trixie | DIST=sid. Needs root.
test-debian:
	@bash scripts/test-debian.sh $(DIST) test

clean:
	rm -rf results .pytest_cache
