"""The command line end to end: list, run (writes a run directory), plot."""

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
