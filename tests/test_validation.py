"""Bad input gets an error naming the field and the offending particle or value."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxspmhd.cli import main
from jaxspmhd.problems import build_setup
from jaxspmhd.validation import InputError, check_state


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
    with pytest.raises(InputError, match=r"unknown option\(s\) \['viscosity'\].*alpha"):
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
    assert "unknown option(s) ['gama']" in err and "gamma" in err
    assert main(["run", "no-such-problem", "--quiet"]) == 2
    assert "unknown problem" in capsys.readouterr().err
    assert main(["run", "sod", "--set", "n", "--quiet"]) == 2
    assert "--set expects key=value" in capsys.readouterr().err
