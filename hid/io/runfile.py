"""Write a :class:`~hid.simulation.simulate.SimulationResult` as MCAP (and CSV).

The MCAP file is a ``hid.session/1`` session (:func:`hid.io.mcap.write_session`,
viewable in Foxglove) with one recording ``hybrid`` holding every time history and, when
the purely numerical solution was computed, a recording ``numerical``. The session
metadata holds the run's ``summary()`` and, for a run of a test plan, the plan
(``hid.plan``: :meth:`hid.simulation.testplan.TestPlan.record`, read back by
:func:`read_run_plan`). CSV files (one per recording) go into a
directory on request; they are written before the MCAP, each atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hid.data.recording import Channel, Recording, Session

#: history name -> (role, unit, description)
CHANNELS = {
    "ag": ("ground_acceleration", "m/s^2", "ground acceleration"),
    "r": ("reference", "m", "target displacement from the integrator"),
    "r_sent": ("reference", "m", "command sent (after extrapolation)"),
    "x": ("displacement", "m", "applied actuator displacement"),
    "x_meas": ("displacement", "m", "measured actuator displacement"),
    "v_act": ("velocity", "m/s", "actuator velocity"),
    "F": ("force", "N", "interface force"),
    "F_meas": ("force", "N", "measured interface force"),
    "F_fb": ("force", "N", "force fed back to the numerical model (with I-modification)"),
    "F_ideal": ("force", "N", "force the specimen would give at the target (perfect tracking)"),
    "E_err": ("other", "J", "cumulative energy added by tracking error, -int (F_fb - F_ideal) dr"),
    "i": ("current", "A", "coil current"),
    "u_coil": ("voltage", "V", "coil voltage commanded over the step ending here"),
    "command": ("reference", "m", "command to the transfer system (controller output, "
                "after the D/A)"),
}


def _channels(H: Mapping[str, np.ndarray], names=tuple(CHANNELS)) -> list[Channel]:
    """Channels of the histories ``H`` has among ``names`` (``ag`` first), then u, v, a.

    ``H`` is a run's :class:`~hid.simulation.histories.Histories`, read as the Mapping it
    is (the simulation sits above this file format, so it is not imported here)."""
    chans = []
    for name in ("ag", *(n for n in CHANNELS if n != "ag")):
        value = H.get(name) if name in names else None
        if value is not None:
            role, unit, desc = CHANNELS[name]
            chans.append(Channel(name, role, value, unit, unit, {"description": desc}))
    for key, unit in (("u", "m"), ("v", "m/s"), ("a", "m/s^2")):
        X = H[key]
        for j in range(X.shape[1]):
            chans.append(Channel(f"{key}{j + 1}", "response", X[:, j], unit, unit,
                                 {"description": f"DOF {j + 1} relative {key}", "dof": j + 1}))
    return chans


def to_session(res) -> Session:
    """The result as a Session (recordings 'hybrid' and 'numerical')."""
    fs = 1.0 / res.h
    name = getattr(res, "recording", "hybrid")     # a tracking run's: "tracking"
    recs = [Recording(name, fs, _channels(res.histories),
                      stimulus="other", metadata={"kind": f"{name} simulation"})]
    if res.numerical is not None:   # its target and force besides u, v, a
        recs.append(Recording("numerical", fs, _channels(res.numerical, ("r", "F")),
                              metadata={"kind": "purely numerical solution (ideal actuator)"}))
    recs += getattr(res, "extra_recordings", list)()   # a tracking run's lab recording
    meta = {k: v for k, v in res.summary().items() if k != "config"}
    if getattr(res, "monte_carlo", None) is not None:   # the rehearsal over the draws
        meta["monte_carlo"] = res.monte_carlo
    session_meta = {"hid.simulation": meta}
    if getattr(res, "plan", None) is not None:   # the test plan it ran (hid simulate)
        session_meta["hid.plan"] = res.plan
    return Session(recs, list(res.frfs), session_meta, "hid simulate")


def read_run_plan(path: str | os.PathLike) -> dict | None:
    """The test plan a run file recorded (``hid.plan`` in its metadata), None if none.

    Parameters
    ----------
    path : str or os.PathLike
        The run file (MCAP) ``hid simulate`` wrote.

    Returns
    -------
    dict or None
        ``{"plan": document, "inputs": {key: {"path", "sha256"}}}``.
    """
    from hid.io.mcap.reader import read_index

    return read_index(path).metadata.get("hid.plan")


def write_csv(session: Session, directory: str | os.PathLike, force: bool = False) -> list[Path]:
    """One CSV per recording, time first, SI units in the header."""
    from hid.io.fileio import atomic_dir, check_writable

    d = Path(directory)
    out = [d / f"{rec.name}.csv" for rec in session.recordings]
    for path in out:
        check_writable(path, force)
    with atomic_dir(d, force) as tmp:  # all files of this run move in together
        for rec, path in zip(session.recordings, out, strict=True):
            cols = ["time [s]"] + [f"{c.name} [{c.unit}]" for c in rec.channels]
            data = np.column_stack([rec.time] + [c.data for c in rec.channels])
            np.savetxt(tmp / path.name, data, delimiter=",", header=",".join(cols),
                       comments="", fmt="%.10g")
    return out


def write_result(res, path: str | os.PathLike, force: bool = False, csv_dir=None) -> Path:
    """Write MCAP (and CSV into ``csv_dir``); refuses to overwrite without ``force``."""
    from hid.io.fileio import check_writable
    from hid.io.mcap import write_session

    check_writable(path, force)
    session = to_session(res)
    if csv_dir is not None:
        write_csv(session, csv_dir, force)
    return write_session(session, path, force)
