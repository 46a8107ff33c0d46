# The two commands of the README. Both run scripts/setup.sh first, which installs whatever
# is missing (Debian packages, .venv, the project) and returns at once when nothing is.
VENV := .venv
OUT ?= results/

.PHONY: demo test setup bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV)/bin/fem-granular reproduce --out $(OUT)

test: setup
	$(VENV)/bin/python -m pytest -q

bench: setup
	$(VENV)/bin/python benchmarks/run_all.py

clean:
	rm -rf results .pytest_cache
