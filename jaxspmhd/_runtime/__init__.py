"""Process-level settings, private: the XLA:CPU option set on import
(:mod:`~jaxspmhd._runtime.xla_flags`), the allocator setting of command-line processes
(:mod:`~jaxspmhd._runtime.allocator`) and JAX's 64-bit switch that a float64 problem
turns on (:mod:`~jaxspmhd._runtime.precision`). docs/performance.md documents them."""
