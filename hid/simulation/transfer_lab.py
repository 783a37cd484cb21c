"""The lab around a transfer-system loop: converters, sensor factors, noise, force delay.

(:class:`Lab` is what :func:`hid.simulation.simulate_transfer.simulate_transfer` and the
vRTHS cases put between the numerical substructure and the transfer system; the run's
:class:`~hid.simulation.runconfig.TransferRunConfig` records it.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hid.simulation.rths_loop import Converters


@dataclass(frozen=True)
class Lab:
    """Converters, sensor factors, sensor noise and the force delay of the loop."""

    converters: Converters | None = None
    disp_v: float = 7.89e-3       # m per V (displacement channel and command)
    force_v: float = 1096.0       # N per V
    noise_rms_v: float = 0.0      # on each channel, white at the loop rate
    force_delay_samples: float = 1.0

    @classmethod
    def benchmark(cls, converters: bool = True, noise: bool = True,
                  force_delay: bool = True) -> Lab:
        """The vRTHS benchmark's lab (``benchmark.toml``), each effect switchable."""
        from hid.simulation.vrths import load_definition

        d = load_definition()
        conv = Converters(int(d["converters"]["bits"]), float(d["converters"]["range_v"]))
        return cls(conv if converters else None, float(d["sensors"]["displacement_m_per_v"]),
                   float(d["sensors"]["force_n_per_v"]),
                   float(d["sensors"]["noise_rms_v"]) if noise else 0.0,
                   float(d["loop"]["force_delay_samples"]) if force_delay else 0.0)

    def to_dict(self) -> dict[str, Any]:
        c = self.converters
        return {"converters": None if c is None else {"bits": c.bits, "range_v": c.range_v},
                "displacement_m_per_v": self.disp_v, "force_n_per_v": self.force_v,
                "noise_rms_v": self.noise_rms_v,
                "force_delay_samples": self.force_delay_samples}
