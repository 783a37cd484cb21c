"""The curves of a design against specimen stiffness (continuous and sampled
Kp limits, delay margin), the deformation per force, the basic root loci, the mass limit and
the eq 7.13 gain schedule, added to a :class:`~hid.design.design_result.DesignResult`.
"""

from __future__ import annotations

import numpy as np

from hid.design import discrete as dsc
from hid.design.delay import delay_margin
from hid.design.design_result import FREQ_HZ, N_STIFF_DISCRETE, DesignResult
from hid.design.feedforward import (
    gain_schedule,
    largest_mass,
)
from hid.design.gain_limits import kp_limits
from hid.design.impedance import deformation_per_force
from hid.design.result_types import (
    LimitCurve,
    MassLimit,
)
from hid.design.root_loci import basic_loci
from hid.models.electromagnetic import EMActuator
from hid.models.loop import loop_polys
from hid.models.specimens import Specimen


def add_curves(res: DesignResult, act: EMActuator, spec: Specimen) -> None:
    g = res.stiffness_grid
    res.delay_margin_stiffness = g[:: max(1, len(g) // 40)]
    for s in res.schemes:
        gl = kp_limits(act, s, g, spec.C, spec.M)
        res.limits_grid[s] = LimitCurve(g, gl.kp_max, gl.kp_min)
        kp = res.schemes[s].kp
        if np.isfinite(kp):
            res.delay_margin_grid[s] = np.array([
                delay_margin(loop_polys(act, s, Specimen(float(k), spec.C, spec.M)), kp)
                for k in res.delay_margin_stiffness])
    if res.dt is not None:
        ks = np.linspace(g[0], g[-1], N_STIFF_DISCRETE)
        res.discrete_stiffness = ks
        for s in res.schemes:
            if spec.M == 0 and spec.C == 0:   # springs: vectorised bisection on max |z|
                res.discrete_grid[s] = dsc.kp_max_bisect_batch(act, s, ks, res.dt)
            else:
                res.discrete_grid[s] = np.array([dsc.discrete_kp_limits(
                    act, s, Specimen(float(k), spec.C, spec.M), res.dt).kp_max for k in ks])
    kp = res.kp
    res.deformation = deformation_per_force(act, kp, FREQ_HZ)
    res.root_loci = basic_loci(act, res.primary, spec, g, kp, res.schemes[res.primary].kp_max)
    res.mass_limit = MassLimit(at_design_kp=largest_mass(act, kp, spec.K, spec.C),
                               at_kp0=largest_mass(act, 0.0, spec.K, spec.C))
    if spec.K > 0 and "ff_r" in res.schemes and np.isfinite(res.schemes["ff_r"].kp):
        x = np.linspace(-0.0254, 0.0254, 101)
        res.schedule = gain_schedule(act, spec.K, res.schemes["ff_r"].kp, x)
