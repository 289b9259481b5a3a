"""jaxspmhd: differentiable, jit-compiled smoothed-particle (magneto)hydrodynamics.

Everything a user calls is reached from here (``import jaxspmhd as jsm``):

- problems: :func:`build_setup`, :func:`list_problems`, :class:`Setup`;
- running: :func:`run`, :class:`Run`, :class:`RunResult`, :class:`SimulationError`,
  :class:`InputError`;
- the step: :func:`make_step`, :func:`make_solver`, :func:`advance`, :class:`Status`,
  :func:`check_status`, :class:`State` (with :class:`Collisionless`), :class:`Params`,
  :class:`Config`, :class:`Box`;
- a whole run as one JAX function: :func:`simulate` (jit, vmap, grad, jvp),
  :class:`Capacities`, :class:`Simulation`, :class:`RunFlags`, :func:`redo_until_fits`;
- schemes and kernels: :class:`VectorPotential`, :class:`DirectInduction`,
  :class:`Hydro`, :func:`get_scheme`, :class:`CubicSpline`, :class:`QuinticSpline`,
  :class:`WendlandC4`, :func:`get_kernel`;
- neighbours: :func:`build_neighbour_list`, :class:`NeighbourList`;
- reading: :func:`read_snapshot`, :func:`read_run`, :func:`write_snapshot`.

Importing jaxspmhd sets one XLA:CPU option before JAX starts its backend (see
docs/performance.md); it is the package's only runtime setting made on import.
"""

from jaxspmhd._runtime.xla_flags import configure as _configure_xla
from jaxspmhd._version import __version__

_configure_xla()  # before JAX starts its backend

from jaxspmhd.core.box import Box  # noqa: E402
from jaxspmhd.core.errors import InputError, SimulationError  # noqa: E402
from jaxspmhd.core.kernels import (  # noqa: E402
    CubicSpline,
    Kernel,
    QuinticSpline,
    WendlandC4,
    get_kernel,
)
from jaxspmhd.core.state import Collisionless, Config, Params, State  # noqa: E402
from jaxspmhd.gravity import DirectGravity, HernquistHalo, TreeGravity  # noqa: E402
from jaxspmhd.integration import (  # noqa: E402
    Capacities,
    RunFlags,
    Simulation,
    Solver,
    Status,
    StepResult,
    advance,
    check_status,
    make_solver,
    make_step,
    redo_until_fits,
    simulate,
)
from jaxspmhd.neighbours import NeighbourList, build_neighbour_list  # noqa: E402
from jaxspmhd.problems import build_setup, list_problems  # noqa: E402
from jaxspmhd.run import (  # noqa: E402
    Run,
    RunData,
    RunResult,
    Setup,
    read_run,
    read_snapshot,
    run,
    write_snapshot,
)
from jaxspmhd.schemes import (  # noqa: E402
    DirectInduction,
    Hydro,
    MagneticScheme,
    VectorPotential,
    get_scheme,
)

__all__ = [
    "Box",
    "DirectGravity",
    "HernquistHalo",
    "Capacities",
    "Config",
    "CubicSpline",
    "DirectInduction",
    "Hydro",
    "InputError",
    "Kernel",
    "MagneticScheme",
    "NeighbourList",
    "Params",
    "QuinticSpline",
    "Run",
    "RunData",
    "RunFlags",
    "RunResult",
    "Setup",
    "Simulation",
    "SimulationError",
    "Solver",
    "State",
    "Collisionless",
    "Status",
    "StepResult",
    "TreeGravity",
    "VectorPotential",
    "WendlandC4",
    "__version__",
    "advance",
    "build_neighbour_list",
    "build_setup",
    "check_status",
    "get_kernel",
    "get_scheme",
    "list_problems",
    "make_solver",
    "make_step",
    "read_run",
    "read_snapshot",
    "redo_until_fits",
    "run",
    "simulate",
    "write_snapshot",
]
