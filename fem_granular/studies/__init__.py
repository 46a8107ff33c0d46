"""What each section of the report computes and claims, the warm `Session` the scenes share,
and the report itself (`report.reproduce`: every scene of demos/, results/report.md)."""

from fem_granular.studies.report import reproduce, run_scene
from fem_granular.studies.session import Session

__all__ = ["Session", "reproduce", "run_scene"]
