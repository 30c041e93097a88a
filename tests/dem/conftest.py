"""Numba at one thread in the DEM tests unless a test says otherwise."""
import numba
import pytest


@pytest.fixture(autouse=True)
def one_numba_thread():
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(1)
