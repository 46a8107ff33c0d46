"""Two facilities of the PETSc C library that petsc4py (3.18 to 3.25) does not expose, called
through ctypes on the library petsc4py itself loaded (so the same PETSc, real or complex):

- `PetscOptionsUsed`: whether an option of the database was ever read by an object. The
  command line reports the options the user gave that nothing read (a misspelt name, or an
  option of a solver the command never builds), like PETSc's `-options_left`, but as one
  line and before the command's output is complete.
- `PetscErrorPrintf`: the function PETSc's error handlers print through. The command line
  sets it to PETSc's own `PetscErrorPrintfNone` for the run, so a PETSc failure is the one
  `error:` line naming it, not that line plus PETSc's 20-line error stack (which also comes
  at exit, from the destruction of an object a failed solve left inconsistent).
  FEM_GRANULAR_DEBUG=1 keeps PETSc's printing.

Both are stable parts of PETSc's public C API. Where the library cannot be reached through
ctypes (a static build), `unused_options` returns None (unknown) and the printer stays.
"""

from __future__ import annotations

import ctypes
import functools


@functools.lru_cache(maxsize=1)
def _library():
    """The shared object of petsc4py's PETSc module: dlsym on it also finds the symbols of
    the libpetsc it was linked with."""
    from petsc4py import PETSc

    try:
        return ctypes.CDLL(PETSc.__file__)
    except OSError:
        return None


def option_used(name: str) -> bool | None:
    """True if option `name` (without the dash) was read from the database by anything."""
    lib = _library()
    fn = getattr(lib, "PetscOptionsUsed", None) if lib is not None else None
    if fn is None:
        return None
    fn.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]
    fn.restype = ctypes.c_int
    used = ctypes.c_int(0)
    if fn(None, name.encode(), ctypes.byref(used)) != 0:
        return None
    return bool(used.value)


def unused_options(groups: dict[str, list[str]]) -> list[str] | None:
    """The keys of `groups` (the user's option names, each with the database names it was
    put under: a shorthand like `-eps_ncv` goes under two prefixes) none of whose names was
    ever read; None if this PETSc cannot tell."""
    out = []
    for given, names in groups.items():
        flags = [option_used(n) for n in names]
        if any(f is None for f in flags):
            return None
        if not any(flags):
            out.append(given)
    return out


_saved_printer = None


def silence_errors(silent: bool = True) -> bool:
    """Make PETSc's error handlers print nothing (`silent`) or restore their printer.
    Returns whether it could."""
    global _saved_printer
    lib = _library()
    if lib is None:
        return False
    try:
        printer = ctypes.c_void_p.in_dll(lib, "PetscErrorPrintf")
        none = ctypes.cast(lib.PetscErrorPrintfNone, ctypes.c_void_p).value
    except (ValueError, AttributeError):
        return False
    if silent:
        if _saved_printer is None:
            _saved_printer = printer.value
        printer.value = none
    elif _saved_printer is not None:
        printer.value = _saved_printer
        _saved_printer = None
    return True
