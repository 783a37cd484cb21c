"""Fixtures shared by the test folders.

The suite's matrices are small (state spaces of a few states, FRFs of a few thousand
lines): a BLAS thread pool only adds contention, most on a shared CI machine, so the tests
and the hid processes they start run BLAS on one thread (set before numpy loads; a value
already in the environment wins).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

from hid.io.paramfile import write_params  # noqa: E402
from hid.models.params import thesis_parameters  # noqa: E402


@pytest.fixture()
def params(tmp_path):
    """The thesis parameter set as a hid.params/1 file (tmp_path/params.toml)."""
    p = tmp_path / "params.toml"
    write_params(thesis_parameters(), p)
    return p
