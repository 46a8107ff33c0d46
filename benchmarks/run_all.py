"""Run every benchmark in benchmarks/ (files bench_*.py), each in its own process with this
interpreter, and print their output. Exit status 1 if any failed.

Run: `.venv/bin/python benchmarks/run_all.py` or `make bench`.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    failed = []
    for script in sorted(HERE.glob("bench_*.py")):
        print(f"=== {script.name} ===", flush=True)
        t0 = time.perf_counter()
        # A process per benchmark: no benchmark's compiled forms or warm caches help another.
        proc = subprocess.run([sys.executable, str(script)], cwd=HERE.parent)
        print(f"=== {script.name}: {'ok' if proc.returncode == 0 else 'FAILED'} in "
              f"{time.perf_counter() - t0:.1f} s ===\n", flush=True)
        if proc.returncode != 0:
            failed.append(script.name)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
