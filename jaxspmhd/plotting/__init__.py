"""Figures (matplotlib, Agg backend): the figure of each problem keyed by its name
(:mod:`~jaxspmhd.plotting.problems`), shared figure helpers and ``plot_run``, which
``jaxspmhd plot DIR`` calls (:mod:`~jaxspmhd.plotting.figures`)."""

from jaxspmhd.plotting.figures import plot_run

__all__ = ["plot_run"]
