"""Fixtures of the report tests (the data they write live in report_fixtures.py)."""

import pytest
from report_fixtures import make_fit_files


@pytest.fixture
def fit_files(tmp_path):
    """(params.toml, [data files]) with provenance hashes, as `hid fit` would leave them."""
    return make_fit_files(tmp_path)
