import math

import pytest

from sole_fem.material import Material


def test_defaults_are_the_papers_foam():
    m = Material()
    assert m.E == 0.32e6 and m.nu == 0.31 and m.model == "linear"
    assert 100.0 <= m.density <= 300.0


def test_lame_parameters_reproduce_E_and_nu():
    m = Material(E=1.0e6, nu=0.25)
    lam, mu = m.lame_lambda, m.lame_mu
    assert lam == pytest.approx(0.4e6) and mu == pytest.approx(0.4e6)
    # back from Lamé: E = μ(3λ + 2μ)/(λ + μ), ν = λ / (2(λ + μ))
    assert mu * (3 * lam + 2 * mu) / (lam + mu) == pytest.approx(1.0e6)
    assert lam / (2 * (lam + mu)) == pytest.approx(0.25)
    assert m.bulk_modulus == pytest.approx(lam + 2 * mu / 3)
    assert m.p_wave_modulus == pytest.approx(lam + 2 * mu)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"E": 0.0}, "E must be > 0"),
        ({"E": -1.0}, "E must be > 0"),
        ({"E": math.inf}, "finite"),
        ({"nu": 0.5}, "(-1, 0.5)"),
        ({"nu": -1.0}, "(-1, 0.5)"),
        ({"nu": 0.7}, "(-1, 0.5)"),
        ({"density": 0.0}, "density must be > 0"),
        ({"density": "x"}, "real number"),
        ({"model": "plastic"}, "linear"),
    ],
)
def test_bad_inputs_raise_clear_errors(kwargs, word):
    with pytest.raises(ValueError) as exc:
        Material(**kwargs)
    assert word in str(exc.value)


def test_dict_round_trip_and_unknown_keys():
    m = Material(E=2e5, nu=0.2, density=150.0, model="neo_hookean")
    assert Material.from_dict(m.to_dict()) == m
    with pytest.raises(ValueError, match="unknown material keys"):
        Material.from_dict({"E": 1e5, "colour": "blue"})
