"""The shared argparse types."""

import argparse

import pytest

from sole_fem.cli_args import nonneg_int


def test_nonneg_int_accepts_zero_and_up_and_names_the_option():
    seed = nonneg_int("seed")
    assert seed("0") == 0 and seed("42") == 42
    with pytest.raises(argparse.ArgumentTypeError, match=r"seed must be an integer >= 0, got -1"):
        seed("-1")
    with pytest.raises(argparse.ArgumentTypeError, match=r"seed must be an integer >= 0, got '1.5'"):
        seed("1.5")


def test_nonneg_int_as_an_argparse_type_is_a_usage_error(capsys):
    p = argparse.ArgumentParser(prog="x")
    p.add_argument("--workers", type=nonneg_int("workers"))
    assert p.parse_args(["--workers", "3"]).workers == 3
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--workers", "many"])
    assert exc.value.code == 2
    assert "workers must be an integer >= 0, got 'many'" in capsys.readouterr().err
