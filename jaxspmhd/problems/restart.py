"""Restarting from a snapshot: everything a run needs is read from the file itself (the
problem, scheme and every option in ``/Parameters``, time, step and next dt in
``/Header``), so a snapshot restarts wherever it was copied and whatever it is named."""

from __future__ import annotations

from typing import Any

import numpy as np

from jaxspmhd.core.errors import InputError
from jaxspmhd.core.state import State
from jaxspmhd.core.validation import check_state
from jaxspmhd.problems import PROBLEMS, build_setup, problem_options
from jaxspmhd.run.io import read_snapshot, snapshot_number, text_attribute
from jaxspmhd.run.setup import Setup


def snapshot_index(path, header: dict[str, Any]) -> int:
    """The output number of a snapshot: ``/Header OutputIndex``, else the number in a
    ``snapshot_NNNN.hdf5`` name, else 0."""
    if "OutputIndex" in header:
        return int(np.ravel(header["OutputIndex"])[0])
    number = snapshot_number(path)
    return 0 if number is None else number


def setup_from_snapshot(path, **overrides: Any) -> tuple[Setup, State, int]:
    """(set-up, state, output index) to continue the run that wrote snapshot ``path``;
    ``overrides`` change options (``t_end`` to run further). The set-up is rebuilt from
    the snapshot's ``/Parameters`` and the state is the snapshot's, checked as an
    initial state is (finite fields, positive masses, particles inside the box).
    Raises :class:`InputError` naming the file and what is wrong."""
    state, meta = read_snapshot(path)
    parameters = meta["parameters"]
    if "problem" not in parameters:
        raise InputError(f"snapshot {path}: /Parameters has no problem attribute")
    problem = text_attribute(parameters["problem"])
    if problem not in PROBLEMS:
        raise InputError(
            f"snapshot {path}: written for problem {problem!r}, which is not one of "
            f"{', '.join(sorted(PROBLEMS))}; restart it from Python with its own set-up"
        )
    scheme = text_attribute(
        parameters.get("scheme", meta["hydro_scheme"].get("Scheme", "hydro"))
    )
    specs = problem_options(problem, scheme)
    options = {k: v for k, v in parameters.items() if k in specs}
    options.update(overrides)
    try:
        setup = build_setup(problem, prepared=False, **options)
        check_state(state, setup.config, all_fields=True)
    except InputError as err:
        raise InputError(f"snapshot {path}: {err}") from None
    if state.position.dtype != setup.state.position.dtype:
        raise InputError(
            f"snapshot {path}: arrays are {state.position.dtype} but its parameters say "
            f"dtype={setup.options['dtype']}"
        )
    if state.n_particles != setup.state.n_particles:
        raise InputError(
            f"snapshot {path}: {state.n_particles} particles, but its parameters build "
            f"{setup.state.n_particles}"
        )

    def dark_count(s: State) -> int:
        return 0 if s.collisionless is None else s.collisionless.n_particles

    if dark_count(state) != dark_count(setup.state):
        raise InputError(
            f"snapshot {path}: {dark_count(state)} collisionless particles, but its "
            f"parameters build {dark_count(setup.state)}"
        )
    return setup, state, snapshot_index(path, meta["header"])
