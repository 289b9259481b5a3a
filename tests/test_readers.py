"""Snapshots load in the readers SPH users have: swiftsimio, yt (through the frontend
jaxspmhd registers) and pynbody, each with units, and the values match ours."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import build_setup, write_snapshot
from jaxspmhd.core.state import Collisionless
from jaxspmhd.run import io


def test_swiftsimio_reads_snapshot_with_units(wave_run):
    swiftsimio = pytest.importorskip("swiftsimio")
    import unyt

    path = io.list_snapshots(wave_run)[-1]
    data = swiftsimio.load(str(path))
    state, _ = io.read_snapshot(path)
    np.testing.assert_allclose(np.asarray(data.gas.coordinates), np.asarray(state.position))
    np.testing.assert_allclose(np.asarray(data.gas.densities), np.asarray(state.density))
    assert data.gas.coordinates.units == unyt.cm
    assert data.gas.velocities.units == unyt.cm / unyt.s
    assert data.gas.densities.units == unyt.g / unyt.cm**3
    assert data.gas.internal_energies.units == (unyt.cm / unyt.s) ** 2
    assert float(data.metadata.time) == pytest.approx(0.12)


def test_yt_loads_snapshot_with_units_and_slices(wave_run, tmp_path):
    yt = pytest.importorskip("yt")
    path = io.list_snapshots(wave_run)[-1]
    ds = yt.load(str(path))
    assert type(ds).__name__ == "JaxspmhdDataset"
    state, _ = io.read_snapshot(path)
    density = ds.all_data()["gas", "density"]
    assert str(density.units) == "g/cm**3"
    ids = np.asarray(ds.all_data()["PartType0", "ParticleIDs"]).astype(int)
    np.testing.assert_allclose(np.asarray(density), np.asarray(state.density)[ids])
    assert float(ds.current_time.to("s")) == pytest.approx(0.12)
    figure = tmp_path / "slice.png"
    yt.SlicePlot(ds, "z", ("gas", "density")).save(str(figure))
    assert figure.stat().st_size > 10_000


def test_yt_domain_follows_the_box(tmp_path):
    """A box that does not start at the origin (the shock tubes' x in [-1, 1)) keeps
    its edges in yt."""
    yt = pytest.importorskip("yt")
    setup = build_setup("sod", n=16, dtype="float64")
    path = write_snapshot(
        tmp_path / "sod.hdf5",
        setup.state,
        setup.config,
        scheme="hydro",
        pressure=np.ones(setup.state.n_particles),
        parameters={"problem": "sod"},
    )
    ds = yt.load(str(path))
    np.testing.assert_allclose(np.asarray(ds.domain_left_edge), setup.config.box.lower)
    right = np.asarray(setup.config.box.lower) + np.asarray(setup.config.box.size)
    np.testing.assert_allclose(np.asarray(ds.domain_right_edge), right)
    x = np.asarray(ds.all_data()["PartType0", "Coordinates"])
    assert x[:, 0].min() < 0 and np.all(x >= np.asarray(ds.domain_left_edge))


def test_pynbody_reads_snapshot_with_units(wave_run):
    pynbody = pytest.importorskip("pynbody")
    path = io.list_snapshots(wave_run)[-1]
    snap = pynbody.load(str(path))
    state, _ = io.read_snapshot(path)
    assert type(snap).__name__ == "SwiftSnap"
    gas = snap.gas
    assert str(gas["rho"].units) == "g cm**-3" and str(gas["pos"].units) == "cm"
    np.testing.assert_allclose(np.asarray(gas["rho"]), np.asarray(state.density))
    assert float(snap.properties["time"].in_units("s")) == pytest.approx(0.12)


def test_collisionless_particles_are_part_type_1_in_every_reader(tmp_path):
    """A snapshot with collisionless particles: PartType1 round-trips through our
    reader and is swiftsimio's dark_matter and yt's PartType1, with the same values."""
    setup = build_setup("sod", n=16, dtype="float64")
    rng = np.random.default_rng(3)
    n_dark = 50
    lower, size = np.asarray(setup.config.box.lower), np.asarray(setup.config.box.size)
    dark = Collisionless(
        position=jnp.asarray(lower + size * rng.uniform(0.1, 0.9, (n_dark, 3))),
        velocity=jnp.asarray(rng.normal(size=(n_dark, 3))),
        mass=jnp.asarray(rng.uniform(1.0, 2.0, n_dark)),
        acceleration=jnp.asarray(rng.normal(size=(n_dark, 3))),
        particle_id=jnp.arange(1000, 1000 + n_dark, dtype=jnp.int32),
    )
    state = setup.state.replace(collisionless=dark)
    path = write_snapshot(
        tmp_path / "dark.hdf5",
        state,
        setup.config,
        scheme="hydro",
        pressure=np.ones(state.n_particles),
        parameters={"problem": "sod"},
    )
    back, _ = io.read_snapshot(path)
    for name in ("position", "velocity", "mass", "acceleration", "particle_id"):
        np.testing.assert_array_equal(
            np.asarray(getattr(back.collisionless, name)), np.asarray(getattr(dark, name))
        )
    swiftsimio = pytest.importorskip("swiftsimio")
    data = swiftsimio.load(str(path))
    np.testing.assert_allclose(np.asarray(data.dark_matter.coordinates), dark.position)
    np.testing.assert_allclose(np.asarray(data.dark_matter.masses), dark.mass)
    yt = pytest.importorskip("yt")
    ds = yt.load(str(path))
    ad = ds.all_data()
    ids = np.asarray(ad["PartType1", "ParticleIDs"]).astype(int) - 1000
    np.testing.assert_allclose(
        np.asarray(ad["PartType1", "Coordinates"]), np.asarray(dark.position)[ids]
    )
    assert ad["PartType0", "Coordinates"].shape[0] == state.n_particles
