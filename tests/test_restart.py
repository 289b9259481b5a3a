"""Restarts from any snapshot, and one-line errors for files that cannot restart."""

import shutil

import h5py
import numpy as np
import pytest
from conftest import QUIET, WAVE

from jaxspmhd.cli import main
from jaxspmhd.run import io


def assert_same_state(path_a, path_b):
    a, _ = io.read_snapshot(path_a)
    b, _ = io.read_snapshot(path_b)
    assert int(a.step) == int(b.step) and float(a.time) == float(b.time)
    for field in ("position", "velocity", "internal_energy", "density", "smoothing_length"):
        x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
        scale = np.max(np.abs(x))
        assert np.max(np.abs(x - y)) <= 1e-12 * scale, f"{field} differs after restart"


def test_restart_reproduces_uninterrupted_run(wave_run, tmp_path):
    out = tmp_path / "restarted"
    snapshot = str(wave_run / io.snapshot_name(1))
    assert main(["run", "--restart", snapshot, "--out", str(out), *QUIET]) == 0
    assert_same_state(wave_run / io.snapshot_name(3), out / io.snapshot_name(3))


def test_restart_from_renamed_copy_elsewhere(wave_run, tmp_path):
    """A snapshot copied to another directory under another name restarts on its own
    (no run.json beside it) and continues the same steps, writing beside itself."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    copy = elsewhere / "my checkpoint.h5"
    shutil.copy(wave_run / io.snapshot_name(1), copy)
    assert main(["run", "--restart", str(copy), *QUIET]) == 0
    assert [p.name for p in io.list_snapshots(elsewhere)] == [
        io.snapshot_name(2),
        io.snapshot_name(3),
    ]
    assert_same_state(wave_run / io.snapshot_name(3), elsewhere / io.snapshot_name(3))
    assert (elsewhere / "diagnostics.csv").exists() and (elsewhere / "run.json").exists()


def test_restart_refuses_to_overwrite_a_run(wave_run, tmp_path, capsys):
    """Restarting inside the run from an earlier snapshot would write over its later
    snapshots: refused unless --overwrite, which reproduces them."""
    run_dir = tmp_path / "copy"
    shutil.copytree(wave_run, run_dir)
    before = (run_dir / io.snapshot_name(3)).read_bytes()
    assert main(["run", "--restart", str(run_dir / io.snapshot_name(1)), *QUIET]) == 2
    err = capsys.readouterr().err
    assert "already holds a run" in err and "--overwrite" in err
    assert (run_dir / io.snapshot_name(3)).read_bytes() == before
    snapshot = str(run_dir / io.snapshot_name(1))
    assert main(["run", "--restart", snapshot, "--overwrite", *QUIET]) == 0
    assert_same_state(wave_run / io.snapshot_name(3), run_dir / io.snapshot_name(3))


def test_fresh_run_refuses_an_existing_run_directory(wave_run, capsys):
    assert main(["run", *WAVE, "--out", str(wave_run), *QUIET]) == 2
    assert "already holds a run" in capsys.readouterr().err


def test_restart_runs_further_with_t_end(wave_run, tmp_path):
    out = tmp_path / "longer"
    last = wave_run / io.snapshot_name(3)
    assert (
        main(["run", "--restart", str(last), "--t-end", "0.2", "--out", str(out), *QUIET])
        == 0
    )
    state, meta = io.read_snapshot(io.list_snapshots(out)[-1])
    assert float(state.time) == pytest.approx(0.2)
    assert float(meta["parameters"]["t_end"]) == 0.2


def _broken_copies(wave_run, tmp_path):
    """(name, file, expected message) for each kind of file that cannot restart."""
    source = wave_run / io.snapshot_name(1)
    cases = []

    def copy(name):
        target = tmp_path / name
        shutil.copy(source, target)
        return target

    truncated = copy("truncated.hdf5")
    data = truncated.read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    cases.append(("truncated", truncated, "truncated or corrupt"))
    text = tmp_path / "notes.hdf5"
    text.write_text("not a snapshot\n")
    cases.append(("not HDF5", text, "not an HDF5 file"))
    foreign = tmp_path / "foreign.hdf5"
    with h5py.File(foreign, "w") as f:
        f.create_group("Header").attrs["BoxSize"] = 1.0
        f.create_group("PartType0").create_dataset("Coordinates", data=np.zeros((4, 3)))
    cases.append(("another code", foreign, "not a jaxspmhd snapshot"))
    missing = copy("missing.hdf5")
    with h5py.File(missing, "a") as f:
        del f["PartType0/Densities"]
    cases.append(("missing field", missing, "missing dataset(s) PartType0/Densities"))
    nan = copy("nan.hdf5")
    with h5py.File(nan, "a") as f:
        f["PartType0/Velocities"][7, 1] = np.nan
    cases.append(("NaN", nan, "velocity of particle 7 is not finite"))
    negative = copy("negative.hdf5")
    with h5py.File(negative, "a") as f:
        f["PartType0/Masses"][3] = -1.0
    cases.append(("negative mass", negative, "mass must be > 0, but particle 3"))
    outside = copy("outside.hdf5")
    with h5py.File(outside, "a") as f:
        f["PartType0/Coordinates"][5, 0] = 1.5
    cases.append(("outside the box", outside, "particle 5 is outside the periodic box"))
    bad_parameter = copy("eta.hdf5")
    with h5py.File(bad_parameter, "a") as f:
        f["Parameters"].attrs["gamma"] = 0.5
    cases.append(
        ("parameter out of range", bad_parameter, "option gamma=0.5 is out of range")
    )
    cases.append(("no such file", tmp_path / "absent.hdf5", "no such file"))
    return cases


def test_bad_snapshots_give_one_line_errors(wave_run, tmp_path, capsys):
    for label, path, expected in _broken_copies(wave_run, tmp_path):
        code = main(["run", "--restart", str(path), "--out", str(tmp_path / "out"), *QUIET])
        err = capsys.readouterr().err.strip()
        assert code == 2, f"{label}: exit code {code}"
        assert len(err.splitlines()) == 1, f"{label}: not one line: {err}"
        assert str(path) in err and expected in err, f"{label}: {err}"
