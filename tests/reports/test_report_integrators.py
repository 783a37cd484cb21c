"""`hid integrators -o plot.png`: the appendix-A properties drawn, checked as pixels."""

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.errors import HidError, OutputExistsError
from hid.reports.integrators import plot_integrators
from hid.simulation.amplification import integrator_properties

#: a drawn figure has far more than this fraction of non-white pixels; an empty one ~0
MIN_INK = 0.02


def _ink(path) -> float:
    from matplotlib.image import imread

    img = imread(path)[..., :3]
    return float(np.mean(np.any(img < 0.9, axis=-1)))


def test_plot_has_ink_and_respects_force(tmp_path):
    props = integrator_properties(["caa", "cd"], np.linspace(0.01, 3, 60))
    out = plot_integrators(props, tmp_path / "p.png")
    assert _ink(out) > MIN_INK
    with pytest.raises(OutputExistsError):
        plot_integrators(props, out)
    with pytest.raises(HidError, match="suffix"):
        plot_integrators(props, tmp_path / "p.txt")


def test_cli_writes_the_plot(tmp_path):
    out = tmp_path / "integrators.png"
    res = CliRunner().invoke(app, ["integrators", "--omega-h", "0.01:2.5", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "no integrator plot" not in res.output
    assert out.exists() and _ink(out) > MIN_INK
