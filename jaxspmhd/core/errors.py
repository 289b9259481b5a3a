"""The two errors users see: bad input, and a run that cannot go on."""


class InputError(ValueError):
    """Invalid initial conditions, parameters, files or command-line input; the message
    names what is wrong and where (one line)."""


class SimulationError(RuntimeError):
    """A run cannot continue: a non-finite value, or a step that its neighbour list
    does not cover and that the caller did not rebuild for."""
