"""Run every benchmark in benchmarks/ (files bench_*.py), each in its own process with this
interpreter, print their output, and at the end repeat every line that states a ratio or a
target (so the comparisons measured in each benchmark's own run are read in one place).
Exit status 1 if any failed.

Run: `.venv/bin/python -m benchmarks.run_all [NAME ...]` (NAME: e.g. `diagram` for
bench_diagram.py only) or `make bench`.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SUMMARY_WORDS = ("ratio", "target", " / ")


def main(argv=None) -> int:
    names = list(sys.argv[1:] if argv is None else argv)
    scripts = [s for s in sorted(HERE.glob("bench_*.py"))
               if not names or s.stem.removeprefix("bench_") in names]
    failed, summary = [], []
    for script in scripts:
        print(f"=== {script.name} ===", flush=True)
        t0 = time.perf_counter()
        # A process per benchmark: no benchmark's compiled forms or warm caches help another.
        proc = subprocess.Popen([sys.executable, "-m", f"benchmarks.{script.stem}"], cwd=HERE.parent,
                                stdout=subprocess.PIPE, text=True)
        for line in proc.stdout:
            print(line, end="", flush=True)
            if any(w in line for w in SUMMARY_WORDS):
                summary.append(f"{script.stem}: {line.strip()}")
        proc.wait()
        print(f"=== {script.name}: {'ok' if proc.returncode == 0 else 'FAILED'} in "
              f"{time.perf_counter() - t0:.1f} s ===\n", flush=True)
        if proc.returncode != 0:
            failed.append(script.name)
    if summary:
        print("=== ratios and targets ===")
        print("\n".join(summary))
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
