"""The drawing workers inherit the parent's objects frozen (gc.freeze): their garbage
collections skip them, and the parent collects as before once they are forked."""

import gc
import multiprocessing as mp

import pytest

from hid.reports.prerender import _fork_pool

pytestmark = pytest.mark.skipif("fork" not in mp.get_all_start_methods(),
                                reason="no fork on this platform")


def test_workers_start_with_the_parents_objects_frozen_and_the_parent_unfrozen():
    assert gc.get_freeze_count() == 0
    inherited = len(gc.get_objects())
    pool = _fork_pool(1)
    try:
        assert gc.get_freeze_count() == 0            # the parent collects everything again
        frozen = pool.apply(gc.get_freeze_count)
    finally:
        pool.close()
        pool.join()
    assert frozen > 0.5 * inherited                 # the worker's collections skip them
