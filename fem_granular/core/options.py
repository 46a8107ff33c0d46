"""PETSc options: every PETSc/SLEPc object of fem-granular has an options prefix.

| prefix                   | object                                                     |
|--------------------------|------------------------------------------------------------|
| `fem_granular_base_`     | SNES of the base state: `-fem_granular_base_snes_monitor`, |
|                          | its KSP/PC: `-fem_granular_base_pc_type`                   |
| `fem_granular_`          | SLEPc EPS of the 1D eigenproblem: `-fem_granular_eps_ncv`, |
|                          | its ST/KSP/PC: `-fem_granular_st_pc_factor_mat_solver_type`|
| `fem_granular_periodic_` | SLEPc EPS of the periodic 2D check                         |
| `fem_granular_evolve_`   | PETSc TS of `evolve`, its SNES/KSP/PC: `..._ts_type bdf`    |
| `fem_granular_lagrangian_` | SLEPc EPS of the K_x = 0 Lagrangian (moving-surface) modes |

The package sets its defaults under these prefixes; an option the user has already put in
PETSc's database (on the command line of a script, with `--petsc-option` of the CLI, or with
`PETSc.Options().setValue`) wins over the default, so `-fem_granular_eps_ncv 40` or
`-fem_granular_base_snes_monitor` work without editing code. For convenience the CLI's
`--petsc-option` also accepts the unprefixed `-eps_*`/`-st_*` (given to the 1D and periodic
eigensolvers) and `-snes_*` (given to the base state).
"""

from __future__ import annotations

from fem_granular.core.errors import InputError


def petsc_options(prefix: str, defaults: dict) -> dict:
    """The defaults the user has not overridden (to be set under `prefix`)."""
    from petsc4py import PETSc

    opts = PETSc.Options()
    return {k: v for k, v in defaults.items() if not opts.hasName(prefix + k)}


def set_defaults(obj, prefix: str, defaults: dict):
    """Give a PETSc/SLEPc object its prefix and defaults, then apply setFromOptions (so the
    user's options for that prefix take effect)."""
    from petsc4py import PETSc

    opts = PETSc.Options()
    pending = petsc_options(prefix, defaults)
    for k, v in pending.items():
        opts[prefix + k] = v
    obj.setOptionsPrefix(prefix)
    obj.setFromOptions()
    for k in pending:
        opts.delValue(prefix + k)


def parse_user_options(items) -> dict:
    """`-name=value`, `-name value` or `-name` (a flag) strings from --petsc-option."""
    out = {}
    for item in items or ():
        text = str(item).strip()
        if not text.startswith("-") or len(text) < 2:
            raise InputError(f"--petsc-option expects '-name=value' or '-name', got {item!r}")
        name, _, value = text[1:].partition("=")
        if " " in name and not value:
            name, _, value = name.partition(" ")
        name = name.strip()
        if not name or not all(c.isalnum() or c == "_" for c in name):
            raise InputError(f"--petsc-option: {name!r} is not a PETSc option name")
        out[name] = value.strip()
    return out


# Unprefixed option families and the prefixes they are given to by --petsc-option.
SHORTHANDS = {"eps_": ("fem_granular_", "fem_granular_periodic_"), "st_": ("fem_granular_", "fem_granular_periodic_"),
              "snes_": ("fem_granular_base_",), "ts_": ("fem_granular_evolve_",)}


def expand_user_options(items) -> dict[str, list[str]]:
    """{the user's option name: the database names it goes under} (a shorthand such as
    `eps_ncv` goes under two prefixes, see SHORTHANDS)."""
    return {name: [prefix + name for prefix in
                   next((p for k, p in SHORTHANDS.items() if name.startswith(k)), ("",))]
            for name in parse_user_options(items)}


def apply_user_options(items) -> dict:
    """Insert the user's options into PETSc's database (before any solver is built)."""
    from petsc4py import PETSc

    parsed = parse_user_options(items)
    opts = PETSc.Options()
    applied = {}
    for name, names in expand_user_options(items).items():
        for full in names:
            opts[full] = parsed[name]
            applied[full] = parsed[name]
    return applied


def unused_user_options(items) -> list[str]:
    """The user's options (as given, `-name[=value]`) that no PETSc object read during the
    command (fem_granular.core.petsc_runtime); [] when PETSc cannot tell."""
    from fem_granular.core.petsc_runtime import unused_options

    parsed = parse_user_options(items)
    unused = unused_options(expand_user_options(items)) or []
    return [f"-{n}" + (f"={parsed[n]}" if parsed[n] else "") for n in unused]


def remove_options(names):
    from petsc4py import PETSc

    opts = PETSc.Options()
    for name in names:
        opts.delValue(name)
