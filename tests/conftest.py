"""Shared fixtures: the built-in seed labs with a fixed, modest segment count (fast tests)."""

import os
import shutil

import pytest
from threadpoolctl import threadpool_limits

from linhydro.lab import load_lab

SEGMENTS = {"pump_hose": 3, "hardline_1": 8, "hardline_2": 6}


@pytest.fixture(scope="session")
def baseline():
    return load_lab("seed_baseline")


@pytest.fixture(scope="session")
def rc_lab():
    return load_lab("seed_rc_filter")


@pytest.fixture(scope="session", autouse=True)
def _one_blas_thread():
    """The networks are small dense systems; several BLAS threads only spin on a busy machine."""
    with threadpool_limits(limits=1):
        yield


@pytest.fixture
def poppler():
    """Path of a poppler tool (pdftoppm, pdftotext): .ci/run installs them; elsewhere a skip."""
    def tool(name: str) -> str:
        path = shutil.which(name)
        if path is None:
            if os.environ.get("CI"):
                pytest.fail(f"{name} (poppler-utils) is not installed; .ci/run installs it")
            pytest.skip(f"{name} (Debian poppler-utils) is not installed")
        return path
    return tool


@pytest.fixture
def refuses():
    """``refuses(edit, field)``: the seed baseline's lab file with ``edit(doc)`` applied must be refused
    with an error that names ``field`` (a regex)."""
    import tomllib

    from linhydro.errors import LabError
    from linhydro.lab import example_path, lab_from_dict

    def check(edit, field: str) -> None:
        doc = tomllib.loads(example_path("seed_baseline").read_text())
        edit(doc)
        with pytest.raises(LabError, match=field):
            lab_from_dict(doc)

    return check
