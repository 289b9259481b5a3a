"""Running a set-up and the run directory: :class:`~jaxspmhd.run.setup.Setup`, the
driver (:func:`~jaxspmhd.run.driver.run`, :class:`~jaxspmhd.run.driver.Run`), the
snapshot format (:mod:`~jaxspmhd.run.io`) and reading a run back
(:func:`~jaxspmhd.run.reader.read_run`)."""

from jaxspmhd.run.driver import Run, RunResult, run
from jaxspmhd.run.io import read_snapshot, write_snapshot
from jaxspmhd.run.reader import RunData, read_run
from jaxspmhd.run.setup import Setup

__all__ = [
    "Run",
    "RunData",
    "RunResult",
    "Setup",
    "read_run",
    "read_snapshot",
    "run",
    "write_snapshot",
]
