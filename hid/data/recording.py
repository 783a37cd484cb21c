"""The data model of what a lab records: recordings (time series), FRFs, sessions.

Everything is SI inside: a :class:`Channel` holds SI samples and remembers the unit its
file used. A measured FRF and a model's prediction are the same :class:`FRF` type, so
fitting, comparing, plotting and reporting share one code path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.arguments import check_array, check_real, check_text, shown
from hid.data.finite import clean
from hid.errors import DataFormatError, MissingChannelError

ROLES = ("stimulus", "displacement", "velocity", "current", "acceleration", "force")
#: further roles for computed channels (simulation outputs); readers accept only ROLES
COMPUTED_ROLES = ("reference", "voltage", "response", "ground_acceleration", "other")
MODES = ("voltage", "current", "current-off")
STIMULI = ("decay", "multisine", "random", "sweep", "sine", "square", "other")

#: one-letter codes used in path names such as ``xs_v`` (displacement over stimulus,
#: voltage mode); ``u`` is the coil voltage of an impedance measurement
ROLE_LETTER = {"displacement": "x", "velocity": "v", "acceleration": "a", "current": "i",
               "stimulus": "s", "force": "f", "voltage": "u"}
MODE_LETTER = {"voltage": "v", "current": "c", "current-off": "o"}


def plain(obj: Any) -> Any:
    """A JSON-safe copy of a metadata value: numpy to Python, keys to str, else str();
    non-finite numbers are kept (:func:`hid.data.finite.clean`, policy ``"keep"``)."""
    return clean(obj, "keep", other="str")


def _check_dict(value: Any, argument: str, where: str) -> None:
    if not isinstance(value, dict):
        raise DataFormatError(f"{where}{argument} = {shown(value)}: a {type(value).__name__} "
                              "is not a dict")


def path_name(output: str, input: str, mode: str) -> str:
    """Name of a measured path: displacement over stimulus in current mode is 'xs_c'."""
    return f"{ROLE_LETTER[output]}{ROLE_LETTER[input]}_{MODE_LETTER[mode]}"


@dataclass
class Channel:
    """One uniformly sampled channel, samples in SI.

    Parameters
    ----------
    name
        The channel's name in its file.
    role
        What it measures: one of :data:`ROLES` (readers) or the computed roles of a
        simulation's output.
    data
        The samples, converted to SI.
    unit
        The SI unit of ``data`` (``m``, ``m/s``, ``A``, ``V``, ``N``...).
    original_unit
        The unit the file used, kept for display and round trips.
    metadata
        Anything else the file said about the channel (JSON-safe).
    """

    name: str
    role: str
    data: np.ndarray
    unit: str
    original_unit: str
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        E = DataFormatError
        check_text(E, "Channel name", self.name)
        where = f"channel '{self.name}': "
        if not isinstance(self.role, str) or self.role not in ROLES + COMPUTED_ROLES:
            raise E(f"{where}role {shown(self.role)} is not one of {', '.join(ROLES)}")
        self.data = check_array(E, "data", self.data, where=where)
        check_text(E, "unit", self.unit, where=where)
        check_text(E, "original_unit", self.original_unit, where=where)
        _check_dict(self.metadata, "metadata", where)


@dataclass
class Recording:
    """Uniformly sampled channels recorded together in one amplifier mode.

    Parameters
    ----------
    name
        The recording's name (unique within a session).
    fs
        Sample rate in Hz.
    channels
        The :class:`Channel` objects, all of the same length.
    mode
        Amplifier mode: one of :data:`MODES`.
    stimulus
        What drove the actuator: one of :data:`STIMULI`.
    t0
        Time of the first sample, s.
    metadata
        What the file said about the recording (added mass, sensor gains...).
    source
        The file it was read from.
    problems
        Problems found on reading (kept for ``hid info`` and the reports).
    """

    name: str
    fs: float
    channels: list[Channel]
    mode: str = "voltage"
    stimulus: str = "other"
    t0: float = 0.0
    metadata: dict[str, Any] = field(default_factory=dict)
    source: str = ""
    problems: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        E = DataFormatError
        check_text(E, "Recording name", self.name)
        where = f"recording '{self.name}': "
        if not isinstance(self.mode, str) or self.mode not in MODES:
            raise E(f"{where}mode {shown(self.mode)} is not one of {', '.join(MODES)}")
        if not isinstance(self.stimulus, str) or self.stimulus not in STIMULI:
            raise E(f"{where}stimulus {shown(self.stimulus)} is not one of {', '.join(STIMULI)}")
        self.fs = check_real(E, "fs", self.fs, where=where, low=0.0, low_open=True,
                             unit="Hz (the sample rate)")
        self.t0 = check_real(E, "t0", self.t0, where=where, unit="s")
        if not isinstance(self.channels, list | tuple) or \
                not all(isinstance(c, Channel) for c in self.channels):
            raise E(f"{where}channels = {shown(self.channels)}: give a list of Channel objects")
        self.channels = list(self.channels)
        _check_dict(self.metadata, "metadata", where)
        if not isinstance(self.problems, list):
            raise E(f"{where}problems = {shown(self.problems)}: give a list of str")
        lengths = {len(c.data) for c in self.channels}
        if len(lengths) > 1:
            raise DataFormatError(
                f"recording '{self.name}': channels have different lengths {sorted(lengths)}"
            )

    @property
    def n_samples(self) -> int:
        return len(self.channels[0].data) if self.channels else 0

    @property
    def duration(self) -> float:
        """Duration in seconds (n_samples / fs)."""
        return self.n_samples / self.fs

    @property
    def time(self) -> np.ndarray:
        return self.t0 + np.arange(self.n_samples) / self.fs

    @property
    def roles(self) -> list[str]:
        return [c.role for c in self.channels]

    def has(self, role: str) -> bool:
        return any(c.role == role for c in self.channels)

    def channel(self, role: str) -> Channel:
        """The first channel with ``role``; :class:`MissingChannelError` if there is none."""
        for c in self.channels:
            if c.role == role:
                return c
        where = f"{self.source}: " if self.source else ""
        raise MissingChannelError(
            f"{where}recording '{self.name}' has no {role} channel (it has: "
            f"{', '.join(self.roles) or 'none'}); record a '{role} [unit]' column"
        )

    def __getitem__(self, role: str) -> np.ndarray:
        return self.channel(role).data


@dataclass
class FRF:
    """A frequency response: measured, or predicted by a model.

    Parameters
    ----------
    freq_hz
        Frequency of each line, Hz.
    response
        Complex output/input in SI (for example m/V).
    input, output
        The roles of the input and output channels (see :data:`ROLES`).
    mode
        Amplifier mode: one of :data:`MODES`.
    coherence
        Coherence of each line (0..1), when measured.
    variance
        Variance of each complex line, E|H - E H|^2, when the estimator knows it.
    name
        The FRF's name (unique within a session).
    metadata
        What the file said about it (added mass, estimator...).
    source
        The file it was read from.
    """

    freq_hz: np.ndarray
    response: np.ndarray
    input: str
    output: str
    mode: str = "voltage"
    coherence: np.ndarray | None = None
    variance: np.ndarray | None = None
    name: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        E = DataFormatError
        check_text(E, "FRF name", self.name)
        where = f"FRF '{self.name}': "
        self.freq_hz = check_array(E, "freq_hz", self.freq_hz, where=where, ndim=None)
        self.response = check_array(E, "response", self.response, where=where, ndim=None,
                                    kind=complex)
        for arr_name in ("coherence", "variance"):
            if getattr(self, arr_name) is not None:
                setattr(self, arr_name, check_array(E, arr_name, getattr(self, arr_name),
                                                    where=where, ndim=None))
        for role_name in ("input", "output"):
            role = getattr(self, role_name)
            if not isinstance(role, str) or role not in ROLES + COMPUTED_ROLES:
                raise E(f"{where}{role_name} {shown(role)} is not one of {', '.join(ROLES)}")
        _check_dict(self.metadata, "metadata", where)
        if self.freq_hz.shape != self.response.shape or self.freq_hz.ndim != 1:
            raise DataFormatError(
                f"FRF '{self.name}': frequency and response lengths differ "
                f"({self.freq_hz.shape} vs {self.response.shape})"
            )
        for arr_name in ("coherence", "variance"):
            arr = getattr(self, arr_name)
            if arr is not None:
                arr = np.asarray(arr, dtype=float)
                if arr.shape != self.freq_hz.shape:
                    raise DataFormatError(f"FRF '{self.name}': {arr_name} length differs")
                setattr(self, arr_name, arr)
        if not isinstance(self.mode, str) or self.mode not in MODES:
            raise E(f"{where}mode {shown(self.mode)} is not one of {', '.join(MODES)}")

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.freq_hz

    @property
    def path(self) -> str:
        """Path name such as 'xs_c' (see :func:`path_name`)."""
        return path_name(self.output, self.input, self.mode)

    def band(self, lo_hz: float, hi_hz: float) -> FRF:
        """The lines with lo_hz <= f <= hi_hz, as a new FRF."""
        keep = (self.freq_hz >= lo_hz) & (self.freq_hz <= hi_hz)
        return FRF(
            self.freq_hz[keep], self.response[keep], self.input, self.output, self.mode,
            None if self.coherence is None else self.coherence[keep],
            None if self.variance is None else self.variance[keep],
            self.name, dict(self.metadata), self.source,
        )


@dataclass
class Session:
    """A whole test session: several recordings and FRFs with metadata and provenance.

    Parameters
    ----------
    recordings
        The time series (:class:`Recording`).
    frfs
        The frequency responses (:class:`FRF`).
    metadata
        Session-wide facts (rig, operator, sensor calibrations...).
    source
        The file it was read from.
    """

    recordings: list[Recording] = field(default_factory=list)
    frfs: list[FRF] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def extend(self, other: Session) -> None:
        self.recordings.extend(other.recordings)
        self.frfs.extend(other.frfs)
