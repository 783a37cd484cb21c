"""An RGB image as a PNG file's bytes, with numpy and zlib only (no PIL, no matplotlib).

The encoder :func:`hid.reports.raster.png_rgb` uses for every report figure: each row
after the first is stored as its difference to the row above (PNG filter 2, "Up"),
which turns a report figure's white space and straight lines into runs of zeros, and the
rows are compressed by zlib at :data:`COMPRESS_LEVEL`, in one IDAT chunk (a PDF embeds
it as it is, ``/Predictor 15``: :mod:`hid.reports.pdf_writer`).
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

#: zlib level of the PNGs (1 fastest .. 9 smallest)
COMPRESS_LEVEL = 3


def encode_rgb(pixels: np.ndarray, level: int = COMPRESS_LEVEL) -> bytes:
    """An 8-bit RGB PNG of ``pixels`` ((rows, columns, 3) uint8), every row after the
    first filtered by its difference to the row above (PNG filter 2, "Up").

    A report figure is mostly white with long horizontal and vertical runs, which that
    filter turns into zeros; PIL's encoder tries all five filters on every row and took
    2.7 times as long for the demo's 28 figures (0.55 s against 0.21 s of CPU), for
    files 5 % smaller. One IDAT chunk, as a PDF embeds it (``/Predictor 15``).
    """
    rows, cols, depth = pixels.shape
    if pixels.dtype != np.uint8 or depth != 3:
        raise ValueError(f"pixels: expected (rows, columns, 3) uint8, got {pixels.dtype} "
                         f"{pixels.shape}")
    flat = np.ascontiguousarray(pixels).reshape(rows, 3 * cols)
    lines = np.empty((rows, 1 + 3 * cols), np.uint8)
    lines[:, 0] = 2                                   # Up
    lines[0, 0] = 0                                   # the first row as it is (None)
    lines[0, 1:] = flat[0]
    np.subtract(flat[1:], flat[:-1], out=lines[1:, 1:])   # modulo 256, as PNG's filter
    header = struct.pack(">IIBBBBB", cols, rows, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header)
            + _chunk(b"IDAT", zlib.compress(lines.tobytes(), level)) + _chunk(b"IEND", b""))


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data)))


__all__ = ["COMPRESS_LEVEL", "encode_rgb"]
