"""Subcommands of `fem-granular`, one module each, found by discovery: every module here
has `register(subparsers)` and an `ORDER` number (its place in `fem-granular --help`). A
command module imports its solvers lazily, so `--help` and bad-input errors do not wait
for dolfinx."""

import importlib
import pkgutil


def modules():
    found = [importlib.import_module(f"{__name__}.{m.name}") for m in pkgutil.iter_modules(__path__)]
    return sorted(found, key=lambda m: m.ORDER)
