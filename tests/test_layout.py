"""The house rules of the package layout (contract tests, physics-free): the module import
graph of fem_granular has no cycle, deferred imports inside functions included; no module
imports another module's private name; forms/ never imports dolfinx or fem_granular; every
subpackage declares its public surface in __all__, and what __all__ names exists.

import-linter (`lint-imports`, run by `make test`) checks the layers contract of
pyproject.toml; this file checks what it does not."""

import ast
import importlib
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ("core", "base", "eigen", "chiefs", "diagram", "evolve", "patterns", "studies", "cli")


def _modules(package: str) -> dict[str, Path]:
    out = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, known) -> set[str]:
    """Every module of `known` that `name` imports anywhere in its source (function bodies
    included); `from package import submodule` counts as importing the submodule."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            subs = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in known]
            found.update(subs)
            if len(subs) < len(node.names):
                found.add(module)
    resolved = set()
    for f in found:
        while f and f not in known:
            f = f.rpartition(".")[0]
        if f and f != name:
            resolved.add(f)
    return resolved


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


@pytest.mark.contract
def test_the_import_graph_has_no_cycle():
    known = _modules("fem_granular")
    graph = {m: _imports(m, p, known) for m, p in known.items()}
    assert _cycles(graph) == []


@pytest.mark.contract
def test_the_cycle_finder_sees_a_deferred_cycle():
    # a -> b at module level, b -> a inside a function: one cycle
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]


@pytest.mark.contract
def test_no_module_imports_a_private_name_of_another():
    offending = []
    for package in ("fem_granular", "forms"):
        for name, path in _modules(package).items():
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module and \
                        node.module.split(".")[0] in ("fem_granular", "forms"):
                    offending += [f"{name}: {node.module}.{a.name}" for a in node.names
                                  if a.name.startswith("_") and not a.name.startswith("__")]
    assert offending == []


@pytest.mark.contract
def test_forms_never_imports_dolfinx_or_the_package():
    for name, path in _modules("forms").items():
        roots = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                roots.add(node.module.split(".")[0])
        assert not roots & {"dolfinx", "fem_granular", "petsc4py", "slepc4py", "mpi4py"}, name


@pytest.mark.contract
@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_every_subpackage_has_a_public_surface(sub):
    module = importlib.import_module(f"fem_granular.{sub}")
    assert module.__doc__ and isinstance(module.__all__, list) and module.__all__
    for name in module.__all__:
        assert hasattr(module, name) or importlib.util.find_spec(f"fem_granular.{sub}.{name}"), \
            f"fem_granular.{sub}.__all__ names {name!r}, which does not exist"
