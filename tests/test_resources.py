"""Free memory and the refusal of work that would not fit."""

import pytest

from sole_fem.errors import InputError
from sole_fem.resources import MEMORY_FRACTION, available_memory, check_memory, format_bytes


def test_available_memory_is_a_plausible_number_of_bytes():
    free = available_memory()
    assert free is None or 10 * 2**20 < free < 2**50


def test_check_memory_refuses_above_the_allowed_fraction():
    free = 10 * 2**30
    check_memory(MEMORY_FRACTION * free - 1, "--mesh 1 2 3", "a coarser mesh", available=free)
    with pytest.raises(
        InputError,
        match=r"^--mesh 1 2 3 needs about 9 GB of memory and 10 GB is free; "
        r"allowed: at most 8 GB \(a coarser mesh\)$",
    ):
        check_memory(9 * 2**30, "--mesh 1 2 3", "a coarser mesh", available=free)


def test_format_bytes():
    assert [format_bytes(v) for v in (512, 2048, 1.5 * 2**20, 3 * 2**30)] == ["512 B", "2 kB", "1.5 MB", "3 GB"]
