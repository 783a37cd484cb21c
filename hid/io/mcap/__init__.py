"""hid's session container: MCAP with declared ros2msg schemas and CDR payloads.

A whole test session (recordings, FRFs, metadata, provenance) goes into one MCAP file
that the standard ``mcap`` tooling reads (``mcap.reader.make_reader``) and Foxglove
displays: every channel declares a ``ros2msg`` schema and its messages are ``cdr``
encoded. The CDR payload of a block is essentially raw little-endian float64 arrays,
so encoding and decoding is ``numpy`` buffer copying, and a recording is written and
read block by block in bounded memory.

On-disk layout (format ``hid.session/1``)
-----------------------------------------
* **Recordings**: one topic ``/recordings/<name>`` per recording, schema
  ``hid_msgs/msg/Block<i>`` (``ros2msg``), message encoding ``cdr``. Each message is a
  block of consecutive samples::

      float64 t0            # time of the block's first sample (s)
      float64 dt            # sample interval 1/fs (s)
      uint64 first_sample   # index of the block's first sample in the recording
      float64[] <field>     # one array per channel, SI units, same length

  CDR_LE: a 4-byte encapsulation header ``00 01 00 00``, then ``t0`` and ``dt`` at
  offsets 0 and 8, ``first_sample`` at 16; each array is a uint32 count, 4 bytes of
  padding (8-byte alignment relative to the end of the header) and the float64 data.
  Field names are channel names made into ros2msg identifiers. ``log_time`` (and
  ``publish_time``) is the block's first sample on the real clock, in nanoseconds since
  1970 UTC: the recording's ``start_utc`` metadata (ISO 8601, the time of its sample 0;
  a TDMS file's ``wf_start_time``), else the session's, else the time of writing, plus
  the block's ``t0``; FRF messages carry the session's clock. Blocks hold
  ``chunk_samples`` samples (the last may be shorter).
* **Plot topics**: one topic ``/plot/<name>`` per recording, schema ``hid_msgs/msg/Plot<i>``:
  one message per kept sample (``float64 t`` and one ``float64`` per channel field), its
  ``log_time`` the sample's time on the real clock, at 50 samples per second (10 for a
  long recording; every sample below that rate), written after the blocks in chunks of
  their own so Foxglove's Plot panel draws the channels over time while readers of the
  blocks skip them (:mod:`hid.io.mcap.plot`). Files without them read the same.
* **Recording header**: a Metadata record ``hid.recording`` per recording with keys
  ``name``, ``topic``, ``json`` and ``crc32`` (of the JSON text). The JSON holds name,
  fs, mode, stimulus, t0, metadata, source, problems and ``channels`` (name, field,
  role, unit, original_unit, metadata each).
* **FRFs**: one topic ``/frfs/<name>`` per FRF with one message, schema
  ``hid_msgs/msg/FRF``: ``float64[] freq_hz, real, imag, coherence, variance``
  (coherence/variance empty when unknown), plus a Metadata record ``hid.frf`` (keys
  ``name``, ``topic``, ``json``, ``crc32``; JSON: name, input, output, mode, metadata,
  source).
* **Session**: Metadata ``hid.format`` (``format = hid.session/1``), ``hid.session``
  (the session's metadata as JSON), ``hid.provenance`` (hid version, writing time,
  writer), and ``hid.index`` written last (samples and blocks per recording).

Integrity: chunk CRCs are validated on read, the summary CRC is checked, and every
JSON record carries its own CRC32, so a truncated or corrupted file raises
:class:`~hid.errors.DataFormatError` naming the file and the fault, never a traceback.

Speed and memory: chunks are uncompressed by default (``compression="zstd"`` makes
quantised lab data 20-30 % smaller and reads about 4x slower). The summary and the
metadata are read with ``mcap.reader``; the bulk blocks are read chunk by chunk from
the summary's chunk index with zero-copy views, so streaming holds one chunk (a few
MiB) in memory and :func:`read_session` holds the samples once.

API: :func:`write_session`, :class:`SessionWriter` (streaming: ``add_recording_header``,
``write_block``, ``add_recording``, ``add_frf``), :func:`read_session`,
:func:`read_index` (headers and counts only), :func:`read_recording`,
:func:`iter_blocks` (streaming), :func:`read_frfs`, :func:`read_frf`,
:func:`read_provenance`.

Modules: :mod:`~hid.io.mcap.cdr` (the CDR codec), :mod:`~hid.io.mcap.schema` (names,
schema text, metadata records), :mod:`~hid.io.mcap.writer`, :mod:`~hid.io.mcap.chunks`
(file checks and the chunk parser) and :mod:`~hid.io.mcap.reader`; the API above is
imported from this package.
"""

from hid.io.mcap.cdr import CDR_HEADER, decode_arrays, encode_arrays
from hid.io.mcap.reader import (
    SessionIndex,
    iter_blocks,
    read_frf,
    read_frfs,
    read_index,
    read_provenance,
    read_recording,
    read_session,
)
from hid.io.mcap.schema import FORMAT, field_name
from hid.io.mcap.writer import (
    COMPRESSIONS,
    DEFAULT_CHUNK_SAMPLES,
    ChannelInfo,
    SessionWriter,
    write_session,
)

__all__ = ["FORMAT", "COMPRESSIONS", "DEFAULT_CHUNK_SAMPLES", "CDR_HEADER", "ChannelInfo",
           "SessionWriter", "SessionIndex", "write_session", "read_session", "read_index",
           "read_recording", "iter_blocks", "read_frfs", "read_frf", "read_provenance",
           "encode_arrays", "decode_arrays", "field_name"]
