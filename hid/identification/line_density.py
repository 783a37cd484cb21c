"""Dense FRFs (an analyser's 24 000 linear lines, 1 Hz - 24 kHz) resampled to log spacing.

A linear line spacing puts 90 % of the lines in the top decade: a fit weighted per line
is then a fit of the voice coil at 3-24 kHz, slow (every model evaluated at every line)
and blind to the resonance the Thiele–Small parameters describe. A stepped-sine analyser
measures at log-spaced lines instead; :func:`log_spaced` gives the fit the same view.
Lines are averaged (complex mean) in bins of equal width in log frequency,
:data:`PER_DECADE` per decade; where the lines are already sparser than that they are
kept as they are. The mean's variance is the lines' variance over their number when the
FRF carries one; its coherence the mean coherence. The result says how many lines went
into the fit, so the report and the CLI can say so.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hid.data.recording import FRF

#: log-spaced lines per decade after resampling (a stepped sine's 1/24-octave grid is 80)
PER_DECADE = 100
#: FRFs with at most this many lines are fitted as they are
MAX_LINES = 2000


def log_spaced(f: FRF, per_decade: int = PER_DECADE) -> FRF:
    """``f`` averaged into log-frequency bins; ``f`` itself if it is not dense."""
    freq = f.freq_hz
    if len(freq) <= MAX_LINES or np.any(freq <= 0):
        return f
    edges = np.log10(freq)
    idx = np.floor((edges - edges.min()) * per_decade).astype(int)
    bins, start, count = np.unique(idx, return_index=True, return_counts=True)
    if len(bins) >= len(freq) // 2:
        return f
    order = np.argsort(idx, kind="stable")
    groups = np.split(order, np.cumsum(count)[:-1])
    mean = np.array([freq[g].mean() for g in groups])
    resp = np.array([f.response[g].mean() for g in groups])
    var = None if f.variance is None else np.array(
        [np.mean(f.variance[g]) / len(g) for g in groups])
    coh = None if f.coherence is None else np.array([np.mean(f.coherence[g]) for g in groups])
    meta = {**f.metadata, "lines_averaged_from": int(len(freq)),
            "lines_per_decade": int(per_decade)}
    return replace(f, freq_hz=mean, response=resp, variance=var, coherence=coh,
                   metadata=meta)


def note(before: FRF, after: FRF) -> str | None:
    """The problem line saying that ``before`` was resampled, or None if it was not."""
    if after is before:
        return None
    return (f"FRF '{before.name or before.path}': its {len(before.freq_hz)} lines were "
            f"averaged to {len(after.freq_hz)} log-spaced lines ({PER_DECADE} per decade) "
            "for the fit, so that every decade counts alike")
