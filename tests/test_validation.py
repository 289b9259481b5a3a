"""Bad input gets an error naming the field and the offending particle or value."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd import build_setup
from jaxspmhd.cli import main
from jaxspmhd.core.validation import InputError, check_state


@pytest.fixture
def wave():
    return build_setup("sound-wave", n=8, dtype="float64")


@pytest.mark.parametrize(
    "field", ["position", "velocity", "mass", "smoothing_length", "internal_energy"]
)
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_fields(wave, field, bad):
    value = getattr(wave.state, field)
    broken = value.at[17].set(bad)
    with pytest.raises(InputError, match=rf"{field} of particle 17 is not finite"):
        check_state(wave.state.replace(**{field: broken}), wave.config)


@pytest.mark.parametrize("field", ["mass", "smoothing_length", "density"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_fields(wave, field, bad):
    broken = getattr(wave.state, field).at[3].set(bad)
    with pytest.raises(InputError, match=rf"{field} must be > 0, but particle 3"):
        check_state(wave.state.replace(**{field: broken}), wave.config)


def test_negative_internal_energy(wave):
    broken = wave.state.internal_energy.at[9].set(-0.5)
    with pytest.raises(InputError, match="internal_energy of particle 9 is negative"):
        check_state(wave.state.replace(internal_energy=broken), wave.config)


def test_particle_outside_periodic_box(wave):
    broken = wave.state.position.at[11, 1].set(1.25)
    with pytest.raises(InputError, match="particle 11 is outside the periodic box along y"):
        check_state(wave.state.replace(position=broken), wave.config)


def test_box_smaller_than_two_supports(wave):
    big_h = jnp.full_like(wave.state.smoothing_length, 0.3)
    with pytest.raises(InputError, match="smaller than two kernel supports"):
        check_state(wave.state.replace(smoothing_length=big_h), wave.config)


def test_unknown_option_lists_valid_ones():
    with pytest.raises(InputError, match=r"unknown option\(s\) viscosity for .*alpha"):
        build_setup("sod", viscosity=1.0)


def test_unknown_problem_lists_valid_ones():
    with pytest.raises(InputError, match="unknown problem 'kelvin'.*sod"):
        build_setup("kelvin")


def test_badly_typed_option():
    with pytest.raises(InputError, match="option n='many': expected int"):
        build_setup("sod", n="many")


def test_command_line_reports_errors(capsys):
    assert main(["run", "sod", "--set", "gama=1.4", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unknown option(s) gama" in err and "gamma" in err
    assert main(["run", "no-such-problem", "--quiet"]) == 2
    assert "unknown problem" in capsys.readouterr().err
    assert main(["run", "sod", "--set", "n", "--quiet"]) == 2
    assert "--set expects key=value" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--t-end", "-1"], "option t_end=-1.0 is out of range: expected float > 0"),
        (["--set", "eta=-1"], "option eta=-1.0 is out of range: expected float >= 0"),
        (["--set", "gamma=1"], "option gamma=1.0 is out of range: expected float > 1"),
        (["--set", "alpha=-0.5"], "option alpha=-0.5 is out of range"),
        (["--n", "2"], "option n=2 is out of range: expected int >= 4"),
        (["--n", "15"], "option n=15 is out of range: expected int >= 4, multiple of 2"),
        (["--set", "skin=0"], "option skin=0.0 is out of range: expected float > 0"),
        (
            ["--set", "kernel=gauss"],
            "option kernel='gauss' is out of range: expected one of",
        ),
        (["--set", "n_outputs=0"], "option n_outputs=0 is out of range"),
        (["--set", "c_courant=2"], "option c_courant=2.0 is out of range"),
        (["--set", "t_end=nan"], "option t_end=nan is out of range"),
        (["--set", "galilean=true"], "option galilean belongs to the vector-potential"),
        (["--set", "reevaluate_density=maybe"], "expected bool"),
    ],
)
def test_bad_values_exit_2_with_one_line(argv, expected, capsys):
    """Each bad value is refused before the run with exit code 2 and one line naming
    the option, the value and the valid range."""
    assert main(["run", "sod", *argv, "--quiet", "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err, err


def test_bad_values_from_python_raise_input_error():
    with pytest.raises(InputError, match="option eta=-1.0 is out of range"):
        build_setup("orszag-tang", n=8, eta=-1.0)
    with pytest.raises(InputError, match="orszag-tang needs n >= 8 and nz >= 6"):
        build_setup("orszag-tang", n=8, nz=3)


def test_list_problem_prints_typed_options(capsys):
    assert main(["list", "orszag-tang"]) == 0
    out = capsys.readouterr().out
    assert "nz" in out and "int >= 0" in out and "galilean" in out and "eta" in out
    assert main(["list", "orszag-tang", "--scheme", "direct-induction"]) == 0
    assert "galilean" not in capsys.readouterr().out
