"""OpenSees as an independent oracle, run in its own process.

openseespy's exit handler prints "Process 0 Terminating" and ends the interpreter its own
way, which swallows pytest's closing summary (and could mask its exit code), so tests
call :func:`run_chain` which runs this file as a subprocess.

Usage: python opensees_oracle.py in.npz out.npz  (in: k, c, m, ag, h; out: u)
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np


def _chain(m, k, c, ag, h):
    import openseespy.opensees as ops

    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    n = len(m)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i in range(n):
        ops.node(i + 1, 0.0, "-mass", m[i])
        ops.uniaxialMaterial("Elastic", 100 + i, k[i])
        ops.uniaxialMaterial("Viscous", 200 + i, c[i], 1.0)
        ops.element("zeroLength", 300 + i, i, i + 1, "-mat", 100 + i, 200 + i, "-dir", 1, 1)
    # one extra value so that round-off in OpenSees' time at the last step stays inside
    ops.timeSeries("Path", 1, "-dt", h, "-values", *ag.tolist(), float(ag[-1]))
    ops.pattern("UniformExcitation", 1, 1, "-accel", 1)
    for cmd in (("constraints", "Plain"), ("numberer", "Plain"), ("system", "FullGeneral"),
                ("algorithm", "Linear"), ("integrator", "Newmark", 0.5, 0.25),
                ("analysis", "Transient")):
        getattr(ops, cmd[0])(*cmd[1:])
    out = np.zeros((len(ag), n))
    for i in range(1, len(ag)):
        if ops.analyze(1, h) != 0:
            raise RuntimeError(f"OpenSees analyze failed at step {i}")
        out[i] = [ops.nodeDisp(j + 1, 1) for j in range(n)]
    ops.wipe()
    return out


def available() -> str | None:
    """None if openseespy runs here, else the reason it does not."""
    probe = subprocess.run([sys.executable, "-c", "import openseespy.opensees"],
                           capture_output=True, text=True)
    return None if probe.returncode == 0 else (probe.stderr.strip().splitlines() or ["?"])[-1]


def run_chain(m, k, c, ag, h, workdir: Path) -> np.ndarray:
    """Displacements of a chain (storey springs k, dashpots c, masses m) under ag."""
    src, dst = workdir / "opensees_in.npz", workdir / "opensees_out.npz"
    np.savez(src, m=m, k=k, c=c, ag=ag, h=h)
    subprocess.run([sys.executable, __file__, str(src), str(dst)], check=True,
                   capture_output=True)
    return np.load(dst)["u"]


if __name__ == "__main__":
    d = np.load(sys.argv[1])
    np.savez(sys.argv[2], u=_chain(d["m"], d["k"], d["c"], d["ag"], float(d["h"])))
