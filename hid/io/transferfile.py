"""Read ``hid.transfer/1`` files (TOML): a linear transfer system given as data.

The schema and its checks are those of :func:`hid.models.transfer_system.transfer_from_dict`
(the model owns what a transfer system is); this module only opens the file, through the
one TOML loader :func:`hid.io.tomldoc.load_toml`, so the models import no file format.
"""

from __future__ import annotations

import os
from pathlib import Path

from hid.io.tomldoc import load_toml
from hid.models.transfer_system import TransferSystem, transfer_from_dict


def read_transfer(path: str | os.PathLike) -> TransferSystem:
    """The transfer system a ``hid.transfer/1`` file describes.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file (``kind`` = tf, ss, servohydraulic or hydraulic).

    Returns
    -------
    TransferSystem
        Its continuous state space u -> [xm, fe].
    """
    p = Path(path)
    return transfer_from_dict(load_toml(p, "transfer-system file"), str(p))
