"""Shared fixtures: the built-in seed labs with a fixed, modest segment count (fast tests)."""

import pytest

from linhydro.lab import load_lab

SEGMENTS = {"pump_hose": 3, "hardline_1": 8, "hardline_2": 6}


@pytest.fixture(scope="session")
def baseline():
    return load_lab("seed_baseline")


@pytest.fixture(scope="session")
def rc_lab():
    return load_lab("seed_rc_filter")
