"""`fem-granular reproduce`: run every scene (one demo script per paper figure or table)
with one shared Session and assemble results/report.md.

A scene is a module demos/fig*.py or demos/table*.py with `scene(out: Path, session, quick: bool) -> str` that
writes its PNG/CSV files into `out` and returns its section of the report (Markdown). A
scene that fails is reported as failed in the report, the others still run, and the
command exits with status 1.

Scene files. Every file a scene writes is one its section links, and every file it links
it wrote in this run: `out` is listed before and after each scene (recursively; a file
counts as written when it is new or its size or modification time changed), and the
written set is compared with the section's references. A mismatch (a stray file, or a
dangling or stale link) makes that scene FAILED, with a one-line reason. The rules:

- A reference is a Markdown link or image target, `[text](path)` / `![alt](path)`, or an
  inline code span that is a relative file path with an output extension (OUTPUT_SUFFIXES,
  e.g. `fig09_dispersion.csv`), relative to `out`.
- An XDMF file names its HDF5 side file: a linked `X.xdmf` also accounts for `X.h5`.
- A scene may write files it does not link, if it declares them: a module-level
  `HELPER_OUTPUTS` tuple of glob patterns relative to `out` (e.g. a work directory a
  distributed computation resumes from, `"fig08_diagram/*"`), each with a comment saying
  why. Such files may be written or not; they are never required.
- `out/cache/` (CACHE_DIR) is the on-disk result cache several scenes share (keyed by all
  inputs, reused across runs): it is not listed at all.
"""

from __future__ import annotations

import fnmatch
import importlib.util
import os
import re
import platform
import sys
import time
from pathlib import Path

from fem_granular.core import InputError, RendererMissing, SolverError
from fem_granular.core.files import write_text
from fem_granular.studies.session import Session

SCENES_ENV = "FEM_GRANULAR_SCENES"
CACHE_DIR = "cache"
OUTPUT_SUFFIXES = (".png", ".csv", ".json", ".xdmf", ".h5", ".bp", ".txt", ".svg", ".pdf",
                   ".npz", ".vtu", ".pvd")
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_CODE = re.compile(r"`([^`\s]+)`")


def listing(out: Path) -> dict[str, tuple[int, int]]:
    """Every file under `out` except the shared cache, as {relative path: (size, mtime_ns)}."""
    out = Path(out)
    found = {}
    for root, dirs, files in os.walk(out):
        rel_root = Path(root).relative_to(out)
        if rel_root == Path("."):
            dirs[:] = [d for d in dirs if d != CACHE_DIR]
        for f in files:
            st = os.stat(os.path.join(root, f))
            found[(rel_root / f).as_posix()] = (st.st_size, st.st_mtime_ns)
    return found


def written(before: dict, after: dict) -> set[str]:
    """Files new or changed between two listings."""
    return {f for f, sig in after.items() if before.get(f) != sig}


def references(section: str) -> set[str]:
    """The files a report section refers to (see the module docstring), as paths relative
    to the output directory."""
    refs = set()
    for target in _LINK.findall(section):
        if "://" in target or target.startswith("#"):
            continue  # a web address or an anchor, not a file of this run
        refs.add(target.split("#", 1)[0])
    for span in _CODE.findall(section):
        if span.lower().endswith(OUTPUT_SUFFIXES) and not span.startswith(("/", "~")):
            refs.add(span)
    return {Path(r).as_posix() for r in refs if r}


def check_scene_files(section: str, wrote: set[str], helpers=()) -> str | None:
    """None when the files a scene wrote are exactly the ones its section refers to (plus
    the HDF5 side files of linked XDMF and the declared helper patterns); otherwise a
    one-line reason."""
    refs = references(section)
    allowed = refs | {r[:-len(".xdmf")] + ".h5" for r in refs if r.endswith(".xdmf")}
    stray = sorted(f for f in wrote if f not in allowed
                   and not any(fnmatch.fnmatchcase(f, pat) for pat in helpers))
    dangling = sorted(refs - set(wrote))
    if not stray and not dangling:
        return None
    parts = []
    if stray:
        parts.append("written but not linked: " + ", ".join(stray))
    if dangling:
        parts.append("linked but not written by this run: " + ", ".join(dangling))
    return "scene files do not match the report's links (" + "; ".join(parts) + ")"


def _mark_failed(section: str, reason: str) -> str:
    """The section with a FAILED line under its heading."""
    head, sep, rest = section.partition("\n")
    if head.startswith("#"):
        return f"{head}\n\n**FAILED**: {reason}\n{sep}{rest}"
    return f"**FAILED**: {reason}\n\n{section}"


def scenes_directory(configured=None) -> Path:
    """Where the scenes are: `configured` (`reproduce --scenes DIR`), else the environment's
    FEM_GRANULAR_SCENES, else the `demos/` folder of the checkout this package was installed
    from (the distribution's record of its editable install, `direct_url.json`)."""
    import json
    from importlib import metadata

    where = configured or os.environ.get(SCENES_ENV)
    if where:
        path = Path(where)
        if not path.is_dir():
            raise InputError(f"scenes directory {str(path)!r} does not exist")
        return path
    # Every installed record of the distribution (a checkout's own fem_granular.egg-info may
    # come first on sys.path): the editable install's says where the checkout is.
    for dist in metadata.distributions(name="fem-granular"):
        try:
            record = json.loads(dist.read_text("direct_url.json") or "{}")
        except ValueError:
            continue
        url = record.get("url", "") if record.get("dir_info", {}).get("editable") else ""
        if url.startswith("file://"):
            path = Path(url[len("file://"):]) / "demos"
            if path.is_dir():
                return path
    raise InputError("no scenes found: this fem-granular is not an editable install of a "
                     f"checkout with demos/; give --scenes DIR or set {SCENES_ENV}")


def scenes(directory=None) -> list[str]:
    """Every demo that reproduces a figure or table (fig*.py, table*.py in the scenes
    directory), in the order of their names: figures by number, then tables."""
    return sorted(p.stem for p in scenes_directory(directory).glob("*.py")
                  if p.stem.startswith(("fig", "table")))


def load_demo(name: str, directory=None):
    where = scenes_directory(directory)
    path = where / f"{name}.py"
    if not path.exists():
        raise InputError(f"no scene {name!r} in {where}")
    spec = importlib.util.spec_from_file_location(f"fem_granular_demos.{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def select(only: str | None, directory=None) -> list[str]:
    known = scenes(directory)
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
    from fem_granular.core import compat

    return f"{compat.version_string()}, Python {platform.python_version()}"


def reproduce(out, only=None, quick=False, scenes_dir=None) -> None:
    from fem_granular.core.files import check_output

    out = check_output(out, what="--out", directory=True)
    names = select(only, scenes_dir)
    out.mkdir(parents=True, exist_ok=True)
    session = Session()
    sections, failures, skipped = [], [], []
    t_all = time.perf_counter()
    for name in names:
        t0 = time.perf_counter()
        print(f"reproduce: {name} ...", file=sys.stderr, flush=True)
        before = listing(out)
        try:
            module = load_demo(name, scenes_dir)
            text = module.scene(out, session, quick)
            status = "ok"
            reason = check_scene_files(text, written(before, listing(out)),
                                       getattr(module, "HELPER_OUTPUTS", ()))
            if reason:
                text = _mark_failed(text, reason)
                status = "FAILED"
                failures.append(f"{name}: {reason}")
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
