"""`fem-granular reproduce`: run every scene (one demo script per paper figure or table)
with one shared Session and assemble results/report.md.

A scene is a module demos/fig*.py or demos/table*.py with `scene(out: Path, session, quick: bool) -> str` that
writes its PNG/CSV files into `out` and returns its section of the report (Markdown). A
scene that fails is reported as failed in the report, the others still run, and the
command exits with status 1.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import sys
import time
from pathlib import Path

from .errors import InputError, RendererMissing, SolverError
from .io import write_text
from .session import Session

DEMOS = Path(__file__).resolve().parents[1] / "demos"



def scenes() -> list[str]:
    """Every demo that reproduces a figure or table (demos/fig*.py, demos/table*.py), in the
    order of their names: figures by number, then tables."""
    return sorted(p.stem for p in DEMOS.glob("*.py") if p.stem.startswith(("fig", "table")))


def load_demo(name: str):
    path = DEMOS / f"{name}.py"
    if not path.exists():
        raise InputError(f"no demo {name!r} in {DEMOS} (the project must be installed "
                         "editable from its checkout: make demo)")
    spec = importlib.util.spec_from_file_location(f"fem_granular_demos.{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def select(only: str | None) -> list[str]:
    known = scenes()
    if only is None:
        return known
    wanted = [w.strip() for w in only.split(",") if w.strip()]
    if not wanted:
        raise InputError(f"--only {only!r} names no scene; scenes: {', '.join(known)}")
    chosen = []
    for w in wanted:
        hits = [s for s in known if s == w or s.startswith(w)]
        if not hits:
            raise InputError(f"unknown scene {w!r}; scenes: {', '.join(known)}")
        chosen += [h for h in hits if h not in chosen]
    return chosen


def _versions() -> str:
    from . import compat

    return f"{compat.version_string()}, Python {platform.python_version()}"


def reproduce(out, only=None, quick=False) -> None:
    from .io import check_output

    out = check_output(out, what="--out", directory=True)
    names = select(only)
    out.mkdir(parents=True, exist_ok=True)
    session = Session()
    sections, failures, skipped = [], [], []
    t_all = time.perf_counter()
    for name in names:
        t0 = time.perf_counter()
        print(f"reproduce: {name} ...", file=sys.stderr, flush=True)
        try:
            text = load_demo(name).scene(out, session, quick)
            status = "ok"
        except RendererMissing as exc:
            text = f"## {name}\n\n**SKIPPED**: {exc}\n"
            status = "skipped"
            skipped.append(f"{name}: {exc}")
        except (SolverError, InputError) as exc:
            text = f"## {name}\n\n**FAILED**: {exc}\n"
            status = "FAILED"
            failures.append(f"{name}: {exc}")
        except Exception as exc:  # a bug in one scene: reported as failed, the others still run
            if os.environ.get("FEM_GRANULAR_DEBUG"):
                raise
            reason = f"internal error ({type(exc).__name__}: {exc})"
            text = f"## {name}\n\n**FAILED**: {reason}\n"
            status = "FAILED"
            failures.append(f"{name}: {reason}")
        dt = time.perf_counter() - t0
        print(f"reproduce: {name} {status} in {dt:.1f} s", file=sys.stderr, flush=True)
        sections.append(text.rstrip() + f"\n\n*Scene run time: {dt:.1f} s.*\n")
    total = time.perf_counter() - t_all
    header = [
        "# fem-granular: reproduction report",
        "",
        "Paper: *Instabilities of granular material undergoing vertical vibrations: a uniformly "
        "driven layer* (copy in `shared/paper/`). Every number below was computed by this run "
        f"({time.strftime('%Y-%m-%d %H:%M:%S')}, {_versions()}); total run time {total:.1f} s"
        + (" with `--quick` (coarse sweeps, not the validated numbers)." if quick else "."),
        "",
        f"Scenes: {', '.join(names)}. Base states solved: {session.stats['base_solves']} "
        f"(reused {session.stats['base_hits']} times across scenes).",
        "",
    ]
    if failures:
        header += ["**Failed scenes:**", ""] + [f"- {f}" for f in failures] + [""]
    if skipped:
        header += ["**Skipped scenes** (a missing optional package, not a failure):", ""] \
            + [f"- {f}" for f in skipped] + [""]
    write_text(out / "report.md", "\n".join(header) + "\n" + "\n".join(sections))
    print(f"reproduce: wrote {out / 'report.md'}", file=sys.stderr)
    if failures:
        raise SolverError(f"{len(failures)} scene(s) failed: " + "; ".join(failures))


def run_scene(scene) -> None:
    """The main guard of every demo: `python demos/NAME.py [--out DIR] [--quick]` runs its
    scene alone and prints its report section."""
    import argparse

    parser = argparse.ArgumentParser(description="run one scene of the report")
    parser.add_argument("--out", default="results", help="output directory (results/)")
    parser.add_argument("--quick", action="store_true", help="coarse sweeps for a fast look")
    args = parser.parse_args()
    print(scene(Path(args.out), Session(), quick=args.quick))
