"""The command line end to end: list, run (writes a run directory), plot."""

import sys

import pytest

from jaxspmhd.cli import main
from jaxspmhd.run import io


def test_list_shows_problems_and_defaults(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "sod:" in out and "sound-wave:" in out and "t_end" in out and "0.2" in out


def test_run_and_plot(tmp_path, capsys):
    out = tmp_path / "sod"
    assert (
        main(
            [
                "run",
                "sod",
                "--n",
                "16",
                "--t-end",
                "0.02",
                "--set",
                "n_outputs=1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert len(io.list_snapshots(out)) == 2
    # The default precision is float32 end to end (x64 mode is on in the tests, so any
    # silent promotion would show up here).
    state, _ = io.read_snapshot(io.list_snapshots(out)[-1])
    assert all(
        getattr(state, f).dtype == "float32"
        for f in ("position", "velocity", "density", "internal_energy", "acceleration")
    )
    assert (out / "sod.png").stat().st_size > 10_000
    assert (out / "diagnostics.png").exists()
    (out / "sod.png").unlink()
    assert main(["plot", str(out)]) == 0
    assert (out / "sod.png").exists()
    assert "figure:" in capsys.readouterr().out


def test_batch_writes_a_run_per_member_equal_to_single_runs(tmp_path, capsys):
    """``--set eta=a,b`` runs both members in one vmapped call; each member's last
    snapshot equals the same member run alone through the driver."""
    import numpy as np

    import jaxspmhd as jsm

    out = tmp_path / "batch"
    options = ["n=8", "dtype=float64", "relax_time=0", "n_outputs=2"]
    argv = ["run", "roberts-flow", "--t-end", "0.004", "--out", str(out), "--quiet"]
    for option in [*options, "eta=0.02,0.06"]:
        argv += ["--set", option]
    assert main([*argv, "--no-plot"]) == 0
    summary = (out / "summary.csv").read_text().splitlines()
    assert summary[0].startswith("eta,status,steps") and len(summary) == 3
    for eta in (0.02, 0.06):
        member = out / f"eta_{eta:g}"
        snapshots = io.list_snapshots(member)
        assert len(snapshots) == 3 and (member / "diagnostics.csv").exists()
        state, _ = io.read_snapshot(snapshots[-1])
        setup = jsm.build_setup(
            "roberts-flow",
            n=8,
            dtype="float64",
            relax_time=0.0,
            n_outputs=2,
            t_end=0.004,
            eta=eta,
        )
        alone = jsm.run(setup, progress=False).state
        assert int(state.step) == int(alone.step)
        np.testing.assert_allclose(state.magnetic_field, alone.magnetic_field, rtol=1e-9)
        np.testing.assert_allclose(state.position, alone.position, rtol=1e-12)
    assert "summary in" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("module", "argv", "message"),
    [
        ("shock_tubes", ["brio-wu", "--set", "width"], "--set expects key=value"),
        ("energy_budget", ["missing.hdf5"], "no such file"),
        ("field_energy", ["missing.hdf5"], "no such file"),
        ("field_budget", ["missing.hdf5", "--cylinder", "20", "2"], "no such file"),
    ],
)
def test_study_scripts_end_bad_input_in_one_line(
    module, argv, message, monkeypatch, capsys
):
    import importlib

    from jaxspmhd.studies._script import run_script

    study = importlib.import_module(f"jaxspmhd.studies.{module}")
    monkeypatch.setattr(sys, "argv", [module, *argv])
    assert run_script(study.main, module) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{module}: error: ") and message in err
