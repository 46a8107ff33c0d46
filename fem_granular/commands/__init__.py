"""Subcommands of `fem-granular`. Each module has `register(subparsers)`; the order here
is the order of `fem-granular --help`. A command module imports its solvers lazily, so
`--help` and bad-input errors do not wait for dolfinx."""

COMMANDS = ["base", "stability", "reproduce"]
