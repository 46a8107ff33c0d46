"""The command line `fem-granular COMMAND ...`: the shared flags and output (`args`), one
module per command (`commands`, found by discovery), and `main.main`, the entry point, with
the error contract. Nothing below the command line imports it."""

__all__ = ["args", "commands", "main"]
