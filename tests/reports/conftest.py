"""Fixtures of the report tests (the data they write live in report_fixtures.py)."""

import pytest
from report_fixtures import make_fit_files


@pytest.fixture
def fit_files(tmp_path):
    """(params.toml, [data files]) with provenance hashes, as `hid fit` would leave them."""
    return make_fit_files(tmp_path)


@pytest.fixture(scope="module")
def fit_report(tmp_path_factory):
    """(params, files, report.html) written once per module for the read-only checks."""
    from hid.reports.report import report

    d = tmp_path_factory.mktemp("fit-report")
    params, files = make_fit_files(d)
    return params, files, report([params, *files], d / "report.html")
