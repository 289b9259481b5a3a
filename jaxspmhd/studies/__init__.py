"""Studies built on whole differentiable runs (:func:`jaxspmhd.simulate`): functions of
physical parameters that ``jax.grad``, ``jax.jvp`` and ``jax.vmap`` apply to."""

from jaxspmhd.studies.roberts import EtaFit, fit_eta, roberts_growth_rate, roberts_history

__all__ = ["EtaFit", "fit_eta", "roberts_growth_rate", "roberts_history"]
