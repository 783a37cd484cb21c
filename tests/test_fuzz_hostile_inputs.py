"""Fuzz suite (issue 12): hostile variants of every kind of input hid reads.

Each property: a reader or option parser either returns a valid result (finite samples,
positive frequencies, finite parameters) or raises a HidError (which the CLI prints as
one line with exit code 2); any other exception is an internal error (exit 1) and fails
the test. Input files are never changed by reading them. The CLI properties check the
exit code and the one line directly. Hypothesis runs derandomized (the same cases on
every CI run) and in process, more than 10^4 cases in all.

Issue 25 added the input kinds of :data:`INPUT_KINDS` (the CSV time-column spellings
``time_s``, ``t``, ``t [s]``, ``Time (s)``, ``time (s)``; UTF-16, CR-only, quoted and
tab-separated decimal-comma CSV; UTF-16 and decimal-comma ZMA and impedance text; MATLAB
v5 and v7.3), one entry each, and a sweep that cuts and corrupts every format at
:data:`N_OFFSETS` offsets.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets import example_params_path, example_session_path, example_structure_path
from hid.errors import HidError

#: the fuzz makes Latin-1 files on purpose; their notes are expected
pytestmark = pytest.mark.filterwarnings("ignore::hid.errors.HidNote")

FAST = settings(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


def fast(n: int) -> settings:
    return settings(FAST, max_examples=n)


#: examples per property (the sum over this module is above 10^4)
N_FILE, N_DOC, N_PARSE, N_CLI = 1200, 1500, 1500, 150

TOKENS = [b"nan", b"inf", b"-inf", b"1e300", b"-1e-300", b"1e-300", b"0", b"-1", b",", b";",
          b"\t", b"\xef\xbb\xbf", b"\xb5", b"\xff\xfe", b"\x00", b"\n", b"#", b"*", b"[",
          b"\"", b"=", b"1,5", b"", b"abc", b"-0"]


def _base_files(root: Path) -> dict[str, Path]:
    """Small valid files of every text and binary format hid reads."""
    from hid.data.recording import Session
    from hid.io.frf_io import write_frf_csv, write_zma
    from hid.io.lvm_io import write_lvm
    from hid.io.mcap import read_session, write_session

    s = read_session(example_session_path())
    rec = s.recordings[0]
    for c in rec.channels:
        c.data = c.data[:120].copy()
    frf = s.frfs[0]
    keep = slice(0, 30)
    frf.freq_hz, frf.response = frf.freq_hz[keep], frf.response[keep]
    frf.coherence = None if frf.coherence is None else frf.coherence[keep]
    frf.variance = None if frf.variance is None else frf.variance[keep]
    out = {"csv": root / "r.csv", "frf": root / "f.csv", "zma": root / "z.zma",
           "lvm": root / "r.lvm", "mcap": root / "s.mcap"}
    from hid.io.csv_io import write_recording_csv

    write_recording_csv(rec, out["csv"])
    write_frf_csv(frf, out["frf"])
    write_zma(frf, out["zma"])
    write_lvm(rec, out["lvm"])
    write_session(Session([rec], [frf]), out["mcap"])
    from hid.io.tdms_io import write_tdms
    from hid.io.uff_io import write_uff

    out["tdms"], out["uff"] = root / "r.tdms", root / "r.uff"
    write_tdms(Session([rec], []), out["tdms"])
    write_uff(Session([rec], [frf]), out["uff"])
    gm = root / "gm.AT2"
    gm.write_text("PEER\nquake\nACCELERATION TIME HISTORY IN UNITS OF G\n"
                  "NPTS=   10, DT=   0.01 SEC\n" + "0.1 0.2 0.1 0.0 -0.1\n" * 2)
    out["at2"] = gm
    return out


@pytest.fixture(scope="module")
def base():
    root = Path(tempfile.mkdtemp(prefix="hid-fuzz-"))
    yield root, _base_files(root)
    shutil.rmtree(root, ignore_errors=True)


@st.composite
def mutated(draw, raw: bytes) -> bytes:
    """Truncations, byte flips, token insertions, token replacements, decimal commas."""
    data = bytearray(raw)
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["cut", "flip", "insert", "replace", "comma", "number"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "cut":
            data = data[:at]
        elif op == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "insert":
            data[at:at] = draw(st.sampled_from(TOKENS))
        elif op == "replace":
            data[at:at + draw(st.integers(1, 8))] = draw(st.sampled_from(TOKENS))
        elif op == "comma":
            data = bytearray(bytes(data).replace(b".", b",", draw(st.integers(1, 50))))
        else:  # swap one number for a hostile one
            text = bytes(data)
            digits = [i for i in range(len(text)) if text[i:i + 1].isdigit()]
            if digits:
                i = draw(st.sampled_from(digits))
                data[i:i + 1] = draw(st.sampled_from(TOKENS[:8]))
    return bytes(data)


def _valid_session(session) -> None:
    for rec in session.recordings:
        assert rec.fs > 0 and math.isfinite(rec.fs)
        for c in rec.channels:
            assert np.isfinite(c.data).all(), (rec.name, c.name)
    for f in session.frfs:
        assert (f.freq_hz > 0).all() and np.isfinite(f.freq_hz).all()
        assert np.isfinite(f.response).all()
        if f.coherence is not None:
            assert ((f.coherence >= 0) & (f.coherence <= 1)).all()
        if f.variance is not None:
            assert (np.isfinite(f.variance) & (f.variance >= 0)).all()


def _read_or_refuse(path: Path, reader) -> None:
    before = path.read_bytes()
    try:
        result = reader(path)
    except HidError:
        result = None
    assert path.read_bytes() == before, "reading changed the input"
    if result is not None:
        _valid_session(result) if hasattr(result, "recordings") else None


#: binary formats: slower readers, fewer cases
BINARY = ("mcap", "tdms", "uff")


@pytest.mark.parametrize("kind", ["csv", "frf", "zma", "lvm", *BINARY])
def test_readers_answer_hostile_files(base, kind):
    from hid.io.readers import read

    root, files = base
    raw = files[kind].read_bytes()
    target = root / f"fuzz_{kind}{files[kind].suffix}"

    @fast(N_FILE if kind not in BINARY else N_FILE // 4)
    @given(data=mutated(raw))
    def check(data):
        target.write_bytes(data)
        _read_or_refuse(target, read)

    check()


def test_ground_motion_reader_answers_hostile_files(base):
    from hid.datasets.ground_motion import read_at2

    root, files = base
    raw = files["at2"].read_bytes()
    target = root / "fuzz.AT2"

    @fast(N_FILE // 2)
    @given(data=mutated(raw))
    def check(data):
        target.write_bytes(data)
        try:
            gm = read_at2(target)
        except HidError:
            return
        assert gm.dt > 0 and np.isfinite(gm.accel).all()

    check()


HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -1.0, 0.0,
                           1.5, "x", True, [], {}, [1.0, "a"], [[1.0]], -4028.0, 10**30])


def _paths(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list) and doc:
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))
    yield prefix


def _swap(doc, path, value):
    import copy

    doc = copy.deepcopy(doc)
    if not path:
        return doc
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return doc


def test_parameter_documents_with_type_swaps():
    from hid.io.paramfile import params_from_dict

    doc = tomllib.loads(Path(example_params_path()).read_text())
    paths = [p for p in _paths(doc) if p]

    @fast(N_DOC)
    @given(path=st.sampled_from(paths), value=HOSTILE)
    def check(path, value):
        try:
            ps = params_from_dict(_swap(doc, path, value), "p.toml")
        except HidError:
            return
        for p in ps.parameters.values():
            assert math.isfinite(p.value) and 0 <= abs(p.value) <= 1e15
            assert p.std is None or math.isfinite(p.std)

    check()


@pytest.mark.parametrize("form", ["chain", "matrix"])
def test_structure_documents_with_type_swaps(form):
    from hid.io.structfile import structure_from_dict

    if form == "chain":
        doc = tomllib.loads(Path(example_structure_path()).read_text())
    else:
        doc = {"schema": "hid.structure/1", "M": [[3.5, 0.0], [0.0, 3.5]],
               "K": [[8056.0, -4028.0], [-4028.0, 4028.0]], "C": [[1.0, 0.0], [0.0, 1.0]],
               "physical_dofs": [1], "physical_stiffness": 4028.0, "influence": [1.0, 1.0]}
    paths = [p for p in _paths(doc) if p]

    @fast(N_DOC // 2)
    @given(path=st.sampled_from(paths), value=HOSTILE)
    def check(path, value):
        try:
            s = structure_from_dict(_swap(doc, path, value), "st.toml")
        except HidError:
            return
        for mat in (s.M, s.C, s.K):
            assert np.isfinite(mat).all()
        assert np.linalg.eigvalsh(s.M).min() > 0
        assert math.isfinite(s.physical_stiffness) and s.physical_stiffness >= 0

    check()


TEXT = st.one_of(st.text(max_size=20), st.sampled_from(
    ["nan", "inf", "-inf", "1e300", "-1e-300", "-5 g", "8.017 g", "1,5", "0", "-0", "1:2",
     "-5:40", "0:40", "nan:1", "1:inf", "2 ms", "R=", "=3", "a=b=c", "1e999", "µg"]))


def test_option_parsers_answer_every_string():
    from hid.cli.cmd_fit import _known_value, _mass
    from hid.cli.common import parse_assignments, parse_range

    @fast(N_PARSE)
    @given(text=TEXT, name=st.sampled_from(["R", "m", "tau_xs_v", "k", "c_m", "zz"]))
    def check(text, name):
        for call in (lambda: parse_range(text, "--band", positive=True),
                     lambda: parse_assignments([text], "--known"),
                     lambda: _known_value(name, text), lambda: _mass("f.csv", text)):
            try:
                out = call()
            except HidError:
                continue
            if isinstance(out, float):
                assert math.isfinite(out) and out >= 0
            elif isinstance(out, tuple):
                assert 0 < out[0] < out[1] < math.inf

    check()


def test_ground_motion_specs_answer_every_string():
    from hid.simulation.excitation import ground_motion

    @fast(N_PARSE // 2)
    @given(kind=st.sampled_from(["sine", "square", "multisine"]),
           f=st.sampled_from(["1", "nan", "inf", "-1", "0", "0.5-20", "20-0.5", "x", "1e300"]),
           T=st.sampled_from(["10", "inf", "nan", "-1", "0", "1e-300", "1e9", "x"]),
           a=st.sampled_from(["0.5", "nan", "inf", "-1", "1e300"]))
    def check(kind, f, T, a):
        try:
            gm = ground_motion(f"{kind}:f={f},a={a},T={T}", 0.01)
        except HidError:
            return
        assert gm.dt > 0 and np.isfinite(gm.accel).all()

    check()


runner = CliRunner()


def _one_line_or_ok(res) -> None:
    assert res.exit_code in (0, 2), (res.exit_code, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr and "internal error" not in res.stderr, res.stderr
    if res.exit_code == 2 and "Invalid value" not in res.stderr:  # click's usage error
        lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
        assert len(lines) == 1, res.stderr


NUMBER = st.sampled_from(["nan", "inf", "-inf", "1e300", "-1e-300", "-1", "0", "1e-7", "x",
                          "1e9", "3"])


def test_cli_numeric_options_exit_0_or_2(tmp_path):
    from hid.io.paramfile import write_params
    from hid.models.params import thesis_parameters

    params = tmp_path / "p.toml"
    write_params(thesis_parameters(), params)
    before = params.read_bytes()

    @fast(N_CLI)
    @given(cmd=st.sampled_from([
        ("simulate", "structure.dt"), ("simulate", "--kp"), ("simulate", "--scale"),
        ("simulate", "actuator.delay"), ("simulate", "--duration"),
        ("simulate", "actuator.u_max"), ("simulate", "realism.noise_x"),
        ("simulate", "excitation.scale"), ("synth", "--fs"), ("synth", "--k3"),
        ("synth", "--friction"), ("integrators", "--zeta"), ("integrators", "--points")]),
        value=NUMBER)
    def check(cmd, value):
        name, opt = cmd
        if name == "integrators":
            res = runner.invoke(app, ["integrators", opt, value, "--points" if opt != "--points"
                                      else "--zeta", "5" if opt != "--points" else "0"])
        else:
            out = tmp_path / "o.mcap"
            extra = ["--duration", "0.05"] if name == "simulate" and opt != "--duration" else []
            # only the refusals are run: a valid value would start a full run
            limit = (["--set", "limits.max_steps=1"] if name == "simulate" else
                     ["--max-samples", "1"])
            given_as = [opt, value] if opt.startswith("--") else ["--set", f"{opt}={value}"]
            res = runner.invoke(app, [name, str(params), "-o", str(out), *given_as, *extra,
                                      *limit])
            if out.exists():
                out.unlink()
        _one_line_or_ok(res)
        assert params.read_bytes() == before

    check()


# ---------------------------------------------------------------- issue 25: new input kinds
# One entry per input kind: a builder writing a small valid file of that kind into a folder
# (and returning its path), and the reader to call. A new kind (a plan file, a controller
# file...) is one more entry in INPUT_KINDS.

def _series(n: int = 60, fs: float = 200.0):
    t = np.arange(n) / fs
    return t, 1e-3 * np.sin(2 * np.pi * 7 * t), 0.3 * np.cos(2 * np.pi * 7 * t)


def _csv_text(header: str = "time [s]", sep: str = ",", decimal: str = ".",
              quote: bool = False, blank: bool = False) -> str:
    q = '"' if quote else ""
    names = [header, "displacement [m]", "current [A]"]
    lines = [sep.join(f"{q}{n}{q}" for n in names)]
    for row in zip(*(c.tolist() for c in _series()), strict=True):
        cells = [repr(v).replace(".", decimal) for v in row]
        lines.append(sep.join(f"{q}{c}{q}" for c in cells))
        if blank:
            lines.append("")
    return "\n".join(lines) + "\n"


def _zma_text(decimal: str = ".") -> str:
    f = np.geomspace(10, 1000, 15).tolist()
    rows = [f"{a!r} {6 + 0.01 * a!r} {math.degrees(math.atan(a / 300))!r}" for a in f]
    return "\n".join(["* export", *(r.replace(".", decimal) for r in rows)]) + "\n"


def _writer(name: str, text: str, encoding: str = "utf-8", eol: str = "\n"):
    def build(root: Path) -> Path:
        p = root / name
        p.write_bytes(text.replace("\n", eol).encode(encoding))
        return p
    return build


def _mat(version: str):
    def build(root: Path) -> Path:
        t, x, i = _series()
        p = root / f"rig_{version}.mat"
        if version == "v5":
            from scipy import io

            io.savemat(p, {"Fe": {"t": t, "x": x, "i": i}})
        else:
            import h5py

            with h5py.File(p, "w") as f:
                g = f.create_group("Fe")
                g["t"], g["x"], g["i"] = t[None, :], x[None, :], i[None, :]
        return p
    return build


MAT_MAP = {"channels": {"Fe.x": ("displacement", "m"), "Fe.i": ("current", "A")},
           "time": "Fe.t"}


def _read_mat(path: Path):
    from hid.io.readers import read

    return read(path, mapping=MAT_MAP)


def _read(path: Path):
    from hid.io.readers import read

    return read(path)


INPUT_KINDS = {
    **{f"csv header {h!r}": (_writer("h.csv", _csv_text(h)), _read)
       for h in ("time_s", "t", "t [s]", "Time (s)", "time (s)")},
    "csv utf-16": (_writer("u16.csv", _csv_text(sep="\t"), "utf-16"), _read),
    "csv cr-only": (_writer("cr.csv", _csv_text(), eol="\r"), _read),
    "csv quoted decimal comma": (_writer("q.csv", _csv_text(decimal=",", quote=True)), _read),
    "csv tab decimal comma": (_writer("tab.csv", _csv_text(sep="\t", decimal=",")), _read),
    "csv blank lines": (_writer("b.csv", _csv_text(blank=True)), _read),
    "zma utf-16": (_writer("z16.zma", _zma_text(), "utf-16"), _read),
    "zma cr-only decimal comma": (_writer("zc.zma", _zma_text(","), eol="\r"), _read),
    "impedance text (.txt)": (_writer("imp.txt", _zma_text()), _read),
    "mat v5": (_mat("v5"), _read_mat),
    "mat v7.3": (_mat("v73"), _read_mat),
}
#: examples per new kind (the kinds above add about 10^3 cases)
N_KIND = 60


@pytest.fixture(scope="module")
def kinds_root():
    root = Path(tempfile.mkdtemp(prefix="hid-fuzz-kinds-"))
    yield root
    shutil.rmtree(root, ignore_errors=True)


@pytest.mark.parametrize("kind", INPUT_KINDS)
def test_new_input_kinds_read_and_answer_hostile_variants(kinds_root, kind):
    """The valid file reads to finite samples; every mutation reads or is refused."""
    build, reader = INPUT_KINDS[kind]
    folder = kinds_root / f"k{list(INPUT_KINDS).index(kind)}"
    folder.mkdir()
    good = build(folder)
    session = reader(good)
    _valid_session(session)
    assert session.recordings or session.frfs
    raw = good.read_bytes()
    target = folder / f"fuzz{good.suffix}"

    @fast(N_KIND)
    @given(data=mutated(raw))
    def check(data):
        target.write_bytes(data)
        _read_or_refuse(target, reader)

    check()


#: cut and corrupt each format at this many offsets, evenly over the file
N_OFFSETS = 40


def _every_format(root: Path, files: dict[str, Path]) -> dict[str, tuple[Path, object]]:
    out = {k: (p, _read) for k, p in files.items() if k != "at2"}
    for version in ("v5", "v73"):
        out[f"mat {version}"] = (_mat(version)(root), _read_mat)
    return out


def test_every_format_truncated_or_corrupted_at_many_offsets(base):
    """Item 2 of issue 25: a file cut, or one byte of it overwritten, at any of many
    offsets reads to valid samples or is refused with one line naming the file; a
    library's own exception (scipy.io's MatReadError, h5py's OSError...) never escapes."""
    root, files = base
    for kind, (src, reader) in _every_format(root, files).items():
        raw = src.read_bytes()
        target = root / f"cut_{kind.replace(' ', '_')}{src.suffix}"
        for at in np.linspace(0, len(raw) - 1, N_OFFSETS).astype(int).tolist():
            for data in (raw[:at], raw[:at] + bytes([raw[at] ^ 0xFF]) + raw[at + 1:]):
                target.write_bytes(data)
                try:
                    result = reader(target)
                except HidError as exc:
                    text = str(exc)
                    assert "\n" not in text, (kind, at, text)
                    assert target.name in text or "recording" in text, (kind, at, text)
                    continue
                _valid_session(result)
