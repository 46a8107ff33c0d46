"""The diagram's versions and accuracy: a leaf that the sweep, the cache and the curves all
read (none of them imports another for these)."""

from __future__ import annotations

from fem_granular.core.provenance import package_version

# Chief eigenvalues are wanted to this absolute accuracy in Omega_r: the error estimate of
# every chief is compared with it (flag `converged`).
ACCURACY = 1e-4
# Bump when a change alters any cached number (search algorithm, record layout).
ALGORITHM_VERSION = "chiefs-5"     # 5: true residuals, verdicts, converged roots, refined scan
# Bump when a change alters a located curve point (enters the curves' cache key).
CURVE_VERSION = 5


def code_version() -> str:
    return f"fem-granular {package_version()} / {ALGORITHM_VERSION}"
