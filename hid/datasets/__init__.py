"""Recordings, readers and writers, bundled examples and synthetic lab data."""

from hid.datasets.recording import FRF, MODES, ROLES, STIMULI, Channel, Recording, Session

__all__ = ["Channel", "Recording", "FRF", "Session", "ROLES", "MODES", "STIMULI"]
