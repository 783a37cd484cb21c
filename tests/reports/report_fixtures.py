"""Shared inputs for the report tests: a small fitted-looking session on disk.

The FRFs are the thesis actuator's own model plus complex Gaussian noise of a known
variance, so the report's residual column has a known truth (about 1 sigma rms).
"""

from pathlib import Path

import numpy as np

from hid.data.recording import FRF
from hid.io.fileio import sha256_file
from hid.io.frf_io import write_frf_csv
from hid.io.paramfile import write_params
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters

#: relative noise of each synthetic FRF line (complex, per component)
NOISE = 0.02
PATHS = ("xs_c", "xs_v", "is_v")
#: a channel name that is HTML markup: it must appear as text in every report
MARKUP = "<b>x</b>"


def _decay_csv(path: Path) -> None:
    fs, wn, zeta = 500.0, 2 * np.pi * 1.53, 0.06
    t = np.arange(int(8 * fs)) / fs
    wd = wn * np.sqrt(1 - zeta**2)
    x = 2e-3 * np.exp(-zeta * wn * t) * np.cos(wd * t) + 1e-4
    x = x + np.random.default_rng(3).normal(0, 2e-6, t.size)
    tt = t
    lines = ["# mode: current-off", "# stimulus: decay",
             f"time [s],displacement:{MARKUP} [m]"]
    lines += [f"{float(a)!r},{float(b)!r}" for a, b in zip(tt, x, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def make_fit_files(tmp_path: Path) -> tuple[Path, list[Path]]:
    """Write the synthetic session and its parameter file into ``tmp_path``."""
    rng = np.random.default_rng(7)
    ps = thesis_parameters()
    act = EMActuator.from_params(ps)
    f = np.linspace(0.5, 40.0, 300)
    files = []
    for path in PATHS:
        model = act.frf(path, f)
        var = 2 * (NOISE * np.abs(model.response)) ** 2
        noise = NOISE * np.abs(model.response) * (rng.normal(size=f.size)
                                                  + 1j * rng.normal(size=f.size))
        frf = FRF(f, model.response + noise, model.input, model.output, model.mode,
                  coherence=np.full(f.size, 0.97), variance=var, name=f"{MARKUP} {path}")
        out = tmp_path / f"frf_{path}.csv"
        write_frf_csv(frf, out)
        files.append(out)
    decay = tmp_path / "decay.csv"
    _decay_csv(decay)
    files.append(decay)
    for p in ps.parameters.values():
        p.status, p.std = "estimated", abs(p.value) * 0.01
    names = ["m", "k", "Bl"]
    ps.correlation_names = names
    ps.correlation = np.array([[1.0, 0.9, 0.3], [0.9, 1.0, 0.2], [0.3, 0.2, 1.0]])
    ps.identifiability = {"rank": 3, "n_parameters": 3, "identifiable": ["m", "k", "Bl"],
                          "unidentifiable": [], "unmeasured": [],
                          "explanations": ["every fitted parameter is determined by the data"]}
    ps.provenance = {"inputs": [{"path": p.name, "sha256": sha256_file(p)} for p in files]}
    params = tmp_path / "params.toml"
    write_params(ps, params)
    return params, files


#: a plot (axes, ticks, labels, curves) inks at least this share of its box...
FIGURE_INK = 0.04
#: ...with more distinct colours than a blank or single-colour frame
FIGURE_COLOURS = 8


def check_region(px, x0, y0, w, h, what):
    """Assert the pixels of one figure's box carry a plot, not an empty frame."""
    import visual

    rows, cols = px.shape[:2]
    region = px[max(int(y0), 0):min(int(y0 + h), rows), max(int(x0), 0):min(int(x0 + w), cols)]
    assert region.size, f"{what}: outside the rendered area"
    ink, colours = visual.ink_fraction(region), visual.distinct_colours(region)
    assert ink > FIGURE_INK, f"{what}: only {ink:.3f} ink; the figure looks empty"
    assert colours > FIGURE_COLOURS, f"{what}: {colours} colours; not a plot"
