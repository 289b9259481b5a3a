"""Snapshots, run directories and restarts."""

import csv
import json

import h5py
import numpy as np
import pytest

from jaxspmhd import Run, build_setup
from jaxspmhd.run import io
from jaxspmhd.run.driver import _own


def test_run_directory_contract(wave_run):
    snaps = io.list_snapshots(wave_run)
    assert [p.name for p in snaps] == [io.snapshot_name(i) for i in range(4)]
    with open(wave_run / "diagnostics.csv") as f:
        rows = list(csv.DictReader(f))
    required = [
        "t",
        "step",
        "dt",
        "E_kin",
        "E_therm",
        "E_mag",
        "E_tot",
        "mean_B",
        "divB_err_mean",
        "divB_err_max",
    ]
    assert set(required) <= set(rows[0])
    assert float(rows[-1]["t"]) == pytest.approx(0.12)
    meta = json.loads((wave_run / "run.json").read_text())
    assert meta["status"] == "finished" and meta["version"]
    assert meta["timing"]["steps"] > 0 and meta["timing"]["particle_updates_per_second"] > 0
    assert meta["parameters"]["gamma"] == pytest.approx(5 / 3)
    # Last snapshot at t_end; no temporary files left behind.
    with h5py.File(snaps[-1]) as f:
        assert float(f["Header"].attrs["Time"][0]) == pytest.approx(0.12)
        assert f["HydroScheme"].attrs["Scheme"] == "hydro"
        assert "MagneticFluxDensities" not in f["PartType0"]
    assert not list(wave_run.glob(".*tmp"))


def test_snapshot_round_trips_every_field(wave_run, tmp_path):
    state, meta = io.read_snapshot(io.list_snapshots(wave_run)[-1])
    setup = build_setup("sound-wave", n=8, dtype="float64")
    path = io.write_snapshot(
        tmp_path / "copy.hdf5",
        state,
        setup.config,
        scheme="hydro",
        pressure=np.ones(state.n_particles),
        parameters={"a": 1},
    )
    again, _ = io.read_snapshot(path)
    for field in state.__dataclass_fields__:
        a, b = np.asarray(getattr(state, field)), np.asarray(getattr(again, field))
        assert a.dtype == b.dtype, field
        np.testing.assert_array_equal(a, b, err_msg=field)


def test_snapshot_written_atomically(tmp_path, monkeypatch):
    setup = build_setup("sound-wave", n=8, dtype="float64")
    target = tmp_path / "snap.hdf5"

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(io.h5py, "File", broken)
    with pytest.raises(OSError):
        io.write_snapshot(
            target,
            setup.state,
            setup.config,
            scheme="hydro",
            pressure=np.ones(setup.state.n_particles),
            parameters={},
        )
    assert not target.exists() and not list(tmp_path.iterdir())


def test_nan_stops_run_and_keeps_last_good_state(tmp_path):
    setup = build_setup("sound-wave", n=8, dtype="float64", t_end=0.1, n_outputs=1)
    # A NaN rate poisons the first half kick of particle 5.
    run = Run(setup, tmp_path, problem="sound-wave", progress=False)
    from jaxspmhd import SimulationError

    state = run.steps(0)
    bad = state.replace(energy_rate=state.energy_rate.at[5].set(np.nan))
    with pytest.raises(SimulationError, match=r"non-finite internal_energy of particle 5"):
        run.execute(bad)
    assert (tmp_path / "last_good.hdf5").exists()
    assert json.loads((tmp_path / "run.json").read_text())["status"].startswith("failed")


def test_donated_steps_leave_the_callers_state_intact(tmp_path):
    """The driver donates the state to its compiled chunk of steps (the result is
    written over it) but only ever a copy it owns: a state handed to ``steps`` or
    ``execute`` stays usable, and runs from it repeat exactly."""
    import jax
    import jax.numpy as jnp

    setup = build_setup("sound-wave", n=8, dtype="float64", t_end=0.05, n_outputs=1)
    run = Run(setup, tmp_path, problem="sound-wave", progress=False)
    start = run.steps(0)
    first = run.steps(4, start)
    again = run.steps(4, start)
    leaves = jax.tree_util.tree_leaves
    for a, b in zip(leaves(first), leaves(again), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    run.execute(start)  # a restart from a state the caller keeps
    assert np.isfinite(np.asarray(start.position)).all()
    assert np.isfinite(np.asarray(setup.state.mass)).all()
    # The chunk does take its input: the buffers of the state passed in are reused.
    owned = _own(start)
    nbr = run.nbrs.build(owned, float("inf"))
    t_inf = jnp.asarray(np.inf, dtype=owned.time.dtype)
    run._advance(owned, run.params, nbr, t_inf, jnp.asarray(2, jnp.int32))
    assert owned.position.is_deleted()
