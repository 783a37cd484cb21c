"""The command line pins BLAS's thread pool to one thread (its matrices are small, and a
pool on a busy machine made a 12-column SVD 300 times slower), unless the user set it."""

import os
import subprocess
import sys

import pytest

from hid.cli.entry import BLAS_THREAD_VARIABLES

CODE = """
import sys
from hid.cli import entry
sys.argv = ["hid", "--version"]
try:
    entry.main()
except SystemExit:
    pass
import numpy  # noqa: F401  (loads BLAS, which reads its variables now)
from threadpoolctl import threadpool_info
print(max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"))
"""


def _blas_threads(**env) -> int:
    base = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", CODE], env=base | env, capture_output=True,
                         text=True, check=True)
    return int(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: BLAS uses one thread anyway")
def test_the_cli_runs_blas_on_one_thread_unless_the_user_says_otherwise():
    assert _blas_threads() == 1
    assert _blas_threads(OPENBLAS_NUM_THREADS="2", OMP_NUM_THREADS="2") == 2
