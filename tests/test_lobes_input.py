"""Bad input to ``machdyn lobes`` (issue 19, items 5 and 6): process files, the cut's
options, the work limits and UFF files. Every case exits 2 with the file (and line) or the
option named and what would be right, before any lobes are computed, and no traceback."""

import os
import subprocess
import sys

import numpy as np
import pytest

from machdyn.cli import MAX_LOBES_MODES, MAX_SDM_WORK, main
from machdyn.errors import MachdynError

BENCH = "x:922,0.011,1.34005e6"
CUT = ["--teeth", "2", "--diameter", "10mm", "--kt", "6e8", "--kn", "2e8",
       "--immersion", "0.05", "--down"]
PROCESS = ("teeth: 2\ndiameter: 10mm\nkt: 6.0e8\nkn: 2.0e8\nimmersion: 0.05\n"
           "milling: down\n")


def run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def no_lobes(monkeypatch):
    """Fail the test if any lobes are computed: the limits come before the work."""
    import machdyn.analysis.lobes_map as lm

    def refuse(*args, **kw):
        raise AssertionError("the lobes were computed before the input was refused")

    monkeypatch.setattr(lm, "compute_lobes", refuse)
    monkeypatch.setattr(lm, "lobes_map", refuse)


def refused(capsys, *args, message):
    code, _, err = run(capsys, *args)
    assert code == 2, err
    assert message in err, err
    assert "Traceback" not in err
    return err


# ------------------------------------------------------------------ process files
@pytest.mark.parametrize("name, data, message", [
    ("latin1.yaml", PROCESS.replace("milling: down", "milling: d\xf6wn").encode("latin-1"),
     "latin1.yaml:6: not UTF-8 text"),
    ("utf16.yaml", PROCESS.encode("utf-16"), "it is UTF-16"),
    ("deep.yaml", (PROCESS + "feed: " + "[" * 3000 + "]" * 3000 + "\n").encode(),
     "deep.yaml:7: lists and mappings are nested deeper than 64 levels"),
    ("twice.yaml", (PROCESS + "teeth: 3\n").encode(),
     "twice.yaml:7: teeth: repeated key (first at line 1)"),
    ("octal.yaml", PROCESS.replace("teeth: 2", "teeth: 010").encode(),
     "octal.yaml:1: 010: a number with a leading zero is octal"),
    ("tiny.yaml", PROCESS.replace("diameter: 10mm", "diameter: 1e-300").encode(),
     "tiny.yaml:2: diameter: 1e-300 m is outside 1e-5 ... 2 m"),
    ("huge.yaml", PROCESS.replace("diameter: 10mm", "diameter: 1e31").encode(),
     "huge.yaml:2: diameter: 1e31 m is outside 1e-5 ... 2 m"),
    ("kt.yaml", PROCESS.replace("kt: 6.0e8", "kt: 1e-300").encode(),
     "kt.yaml:3: kt: 1e-300 N/m² is outside 1e5 ... 1e11 N/m²"),
    ("kn.yaml", PROCESS.replace("kn: 2.0e8", "kn: 200").encode(),
     "kn.yaml:4: kn: 200 N/m² is outside"),
    ("teeth.yaml", PROCESS.replace("teeth: 2", "teeth: 1000").encode(),
     "teeth.yaml:1: teeth: 1000 teeth is outside 1 ... 200"),
    ("rpm.yaml", (PROCESS + "rpm: [8000, 1.0e-9]\n").encode(),
     "rpm.yaml:7: rpm: 1e-09 rpm is outside 1 ... 1e6 rpm"),
    ("feed.yaml", (PROCESS + "feed: [true, 0, 0]\n").encode(),
     "feed.yaml:7: feed: [True, 0, 0] must be 3 finite numbers"),
    ("extra.yaml", (PROCESS + "helix: 30\n").encode(), "extra.yaml:7: unknown field(s) helix"),
])
def test_bad_process_file_named_with_its_line(capsys, tmp_path, no_lobes, name, data,
                                              message):
    path = tmp_path / name
    path.write_bytes(data)
    err = refused(capsys, "lobes", "--process", path, "--modal", BENCH, message=message)
    assert err.startswith("machdyn: error: --process ")


def test_a_process_file_reads_as_before(capsys, tmp_path):
    """The reader of model files gives the same cut: the lobes equal those of the options."""
    path = tmp_path / "cut.yaml"
    path.write_text(PROCESS + "rpm: \"8000:16000:5\"\n")
    code, a, err = run(capsys, "lobes", "--process", path, "--modal", BENCH, "--json")
    assert code == 0, err
    code, b, err = run(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", "8000:16000:5",
                       "--json")
    assert code == 0, err
    assert a == b


def test_a_fifo_is_refused_without_waiting(capsys, tmp_path):
    """A FIFO as the process file blocked the read for good: it is refused before it is
    opened (in a subprocess, so that the old behaviour fails by its timeout instead of
    hanging the suite). As a UFF file it is named a FIFO too."""
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs here")
    fifo = tmp_path / "cut.yaml"
    os.mkfifo(fifo)
    try:
        res = subprocess.run([sys.executable, "-m", "machdyn", "lobes", "--process",
                              str(fifo), "--modal", BENCH],
                             capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:  # (run has killed the blocked reader)
        pytest.fail("--process FIFO: still waiting after 60 s")
    assert res.returncode == 2, res.stderr
    assert f"--process {fifo} is a FIFO (named pipe), not a regular file" in res.stderr
    assert "Traceback" not in res.stderr
    refused(capsys, "lobes", *CUT, "--uff", fifo,
            message=f"--uff {fifo} is a FIFO (named pipe), not a regular file")


@pytest.mark.skipif(not os.path.exists("/dev/urandom"), reason="no /dev/urandom")
def test_a_device_is_refused(capsys, no_lobes):
    refused(capsys, "lobes", "--process", "/dev/urandom", "--modal", BENCH,
            message="--process /dev/urandom is a character device, not a regular file")
    refused(capsys, "lobes", *CUT, "--uff", "/dev/urandom",
            message="--uff /dev/urandom is a character device")


def test_a_folder_and_a_large_file_are_refused(capsys, tmp_path, no_lobes):
    from machdyn.cli import MAX_PROCESS_BYTES

    refused(capsys, "lobes", "--process", tmp_path, "--modal", BENCH,
            message="is a folder, not a regular file")
    big = tmp_path / "big.yaml"
    big.write_bytes(PROCESS.encode() + b"#" * MAX_PROCESS_BYTES)
    refused(capsys, "lobes", "--process", big, "--modal", BENCH,
            message=f"more than the limit of {MAX_PROCESS_BYTES:,}")


# ------------------------------------------------------------------ the cut's options
@pytest.mark.parametrize("option, value, message", [
    ("--kt", "-6e8", "--kt: -6e8 N/m² is outside 1e5 ... 1e11 N/m²"),
    ("--kn", "-2e8", "--kn: -2e8 N/m² is outside"),
    ("--kt", "600", "700 N/mm² is 7e8 N/m²"),
    ("--teeth", "1000", "--teeth: 1000 teeth is outside 1 ... 200"),
    ("--teeth", "2.5", "--teeth: teeth must be a whole number 1 ... 200"),
    ("--diameter", "1e31", "--diameter: 1e31 m is outside 1e-5 ... 2 m"),
    ("--immersion", "1e-300", "a_e/D must be in [0.0001, 1]"),
])
def test_bad_cut_option(capsys, no_lobes, option, value, message):
    args = list(CUT)
    args[args.index(option) + 1] = value
    err = refused(capsys, "lobes", *args, "--modal", BENCH, message=message)
    assert "usage:" not in err


def test_the_most_teeth_are_accepted(capsys):
    args = list(CUT)
    args[args.index("--teeth") + 1] = "200"
    code, _, err = run(capsys, "lobes", *args, "--modal", BENCH, "--rpm", "8000,9000",
                       "--json")
    assert code == 0, err


@pytest.mark.parametrize("depth, message", [
    ("1e300", "--depth: 1e300 m is outside 1e-6 ... 1 m"),
    ("1e-300mm", "--depth: 1e-303 m is outside"),
])
def test_depth_in_range(capsys, no_lobes, depth, message):
    refused(capsys, "lobes", *CUT, "--axis", "X=-0.4:0.4:3", "--depth", depth,
            message=message)


def test_rpm_in_range(capsys, no_lobes):
    refused(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", "1e-20:1e4:11",
            message="--rpm: 1e-20 rpm is outside 1 ... 1e6 rpm")
    refused(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", ",".join(["9000"] * 100_001),
            message="100,001 spindle speeds, more than 100,000")


@pytest.mark.parametrize("mode, message", [
    ("922,0.011,1e-300", "the stiffness: 1e-300 N/m is outside 1000 ... 1e13 N/m"),
    ("1e-300,0.011,1e6", "the frequency: 1e-300 Hz is outside 1 ... 1e6 Hz"),
    ("922,1e-300,1e6", "the damping ratio 1e-300 is outside [1e-05, 1)"),
])
def test_modal_parameters_in_range(capsys, no_lobes, mode, message):
    refused(capsys, "lobes", *CUT, "--modal", mode, message=message)


# ------------------------------------------------------------------ work and memory
def _modes(n: int) -> str:
    return ";".join(f"x:{f:.6g},0.01,1e7" for f in np.geomspace(100, 5000, n))


def test_many_modes_refused_before_the_work(capsys, no_lobes):
    """3,600 modes took 2.15 GiB in the zero-order method (16 bytes a mode and chatter
    frequency, up to 40,000 of them) and died with a MemoryError."""
    refused(capsys, "lobes", *CUT, "--modal", _modes(MAX_LOBES_MODES + 1),
            message=f"{MAX_LOBES_MODES + 1} modes, more than {MAX_LOBES_MODES}")
    refused(capsys, "lobes", *CUT, "--modal", "922,0.011,1e6;" * 51,
            message="102 modes (an unprefixed mode counts along x and y)")
    refused(capsys, "lobes", *CUT, "--modes", str(MAX_LOBES_MODES + 1),
            message=f"--modes must be 1 ... {MAX_LOBES_MODES}")


def test_semi_discretisation_work_is_bounded(capsys, no_lobes):
    """speeds x steps x (2 n + 10)^3 for the n modes kept, above MAX_SDM_WORK, is refused;
    so are step matrices of one speed above MAX_SDM_SPEED_BYTES."""
    n = 40                        # kept by --keep 0
    work = 401 * 40 * (2 * n + 10) ** 3
    assert work > MAX_SDM_WORK
    refused(capsys, "lobes", *CUT, "--modal", _modes(n), "--method", "sdm", "--keep", "0",
            message=f"401 speeds x 40 steps x (2 n + 10)^3 with n = {n} modes kept by --keep")
    refused(capsys, "lobes", *CUT, "--modal", _modes(60), "--method", "sdm", "--keep", "0",
            "--rpm", "8000,9000", "--steps", "400",
            message="the step matrices of one speed")
    # a map counts every --modes: the modes kept at a pose are known only there
    refused(capsys, "lobes", *CUT, "--axis", "X=-0.4:0.4:3", "--method", "sdm",
            "--modes", "60", message="with n = 60 --modes")


def test_semi_discretisation_keeps_what_it_needs(capsys):
    """The work is that of the modes --keep keeps: 40 modes of which one dominates run."""
    modes = "x:922,0.011,1.34005e6;" + ";".join(
        f"y:{f:.6g},0.05,1e12" for f in np.geomspace(3000, 9000, 39))
    code, text, err = run(capsys, "lobes", *CUT, "--modal", modes, "--method", "sdm",
                          "--rpm", "17000,18000", "--steps", "20", "--json")
    assert code == 0, err
    import json

    assert json.loads(text)["modes"] == 1


def test_map_size_is_bounded(capsys, no_lobes):
    refused(capsys, "lobes", *CUT, "--axis", "X=-0.4:0.4:1001", "--axis", "Z=-0.2:0.2:101",
            "--rpm", "5000:25000:401",
            message="101,101 poses x 401 speeds = 40,541,501 depths, more than 10,000,000")


# ------------------------------------------------------------------ printed units
def test_every_printed_speed_and_depth_has_its_unit():
    """A single stable speed was printed without rpm, and a depth without a boundary as
    "stable (no boundary) mm"."""
    import io

    from rich.console import Console

    import machdyn.cli as cli
    from machdyn.analysis.lobes_map import LobesMap

    m = LobesMap(("X",), np.array([[0.0], [1.0]]), np.array([1000.0, 2000.0, 3000.0]),
                 np.array([[5e-3, 1e-3, 6e-3], [4e-3, np.inf, 7e-3]]),
                 np.full((2, 3), 50.0), np.zeros((2, 3), int), np.zeros((2, 3), bool), "zoa")
    buf = io.StringIO()
    orig = Console.__init__

    def to_buffer(self, *a, **kw):
        orig(self, *a, file=buf, width=200, **kw)

    Console.__init__ = to_buffer
    try:
        cli._print_lobes_map(m, "test", 3.5e-3, None)
        inf = LobesMap(("X",), np.array([[0.0]]), np.array([1000.0, 2000.0]),
                       np.full((1, 2), np.inf), np.full((1, 2), np.nan),
                       np.full((1, 2), -1), np.zeros((1, 2), bool), "zoa")
        cli._print_lobes_map(inf, "test", None, None)
    finally:
        Console.__init__ = orig
    text = buf.getvalue()
    assert "stable at every pose at 3.5 mm: 1000 rpm; 3000 rpm" in text, text
    assert "worst case over the poses: stable (no boundary) at 1000 rpm" in text, text
    assert "(no boundary) mm" not in text


# ------------------------------------------------------------------ UFF files
def _xy_frf(dirs=("x", "y")):
    from machdyn.analysis.chatter import ModalDynamics
    from machdyn.analysis.frf import FRF, Channel

    dyn = ModalDynamics.from_directions(x=[(900.0, 0.02, 2e7)], y=[(1100.0, 0.03, 3e7)])
    f = np.linspace(0.0, 2000.0, 401)
    h = dyn.receptance(f)
    sel = [("x", "y").index(d) for d in dirs]
    chans = tuple(Channel("tcp", d) for d in dirs)
    return FRF(f, h[np.ix_(sel, sel)], chans, chans, "modal")


def test_read_uff_of_one_record(tmp_path):
    """``frf --dir x --out`` writes one record, for which pyuff returns the record itself,
    not a list: read_uff ended in an AttributeError."""
    from machdyn.io.uff import read_uff, write_uff

    res = _xy_frf(("x",))
    path = write_uff(tmp_path / "one.uff", res)
    back = read_uff(path)
    assert [c.name for c in back.outputs] == ["tcp:x"] == [c.name for c in back.inputs]
    np.testing.assert_allclose(back.frequency_hz, res.frequency_hz, rtol=1e-11)
    np.testing.assert_allclose(back.H, res.H, rtol=1e-10, atol=1e-20)


def test_frf_dir_x_out_reads_back(capsys, tmp_path):
    from machdyn.io.uff import read_uff

    code, _, err = run(capsys, "frf", "--pose", "X=0.4", "--dir", "x", "--fmax", "300",
                       "--lines", "60", "--out", tmp_path / "f")
    assert code == 0, err
    back = read_uff(tmp_path / "f" / "frf.uff")
    assert back.H.shape == (1, 1, 61)


def _damaged(text: str, record: int, how: str) -> str:
    """``text`` with the first data line of record ``record`` (0-based) damaged."""
    lines = text.split("\n")
    starts = [i for i, t in enumerate(lines) if t.strip() == "-1"][::2]
    i = starts[record] + 13            # "-1", "58", 5 ID lines, 6 header lines
    if how == "short":                 # one value of the line lost: an odd count
        lines[i] = lines[i][:60]
    elif how == "nan":
        lines[i] = lines[i][:20] + f"{'nan':>20}" + lines[i][40:]
    elif how == "direction":
        # record 6, the node and direction line: the response direction not a number
        head = lines[starts[record] + 7].split()
        head[6] = "x"
        lines[starts[record] + 7] = " ".join(head)
    return "\n".join(lines)


@pytest.mark.parametrize("how, message", [
    ("short", "record 2: 401 abscissa values but 400 ordinates"),
    ("nan", "record 2: the record holds values that are not finite"),
])
def test_damaged_uff_records_are_named(capsys, tmp_path, no_lobes, how, message):
    """A record that lost a value ended in an IndexError traceback (its abscissa one longer
    than its ordinate); now the file, the record and its line are named."""
    from machdyn.io.uff import read_uff, write_uff

    path = write_uff(tmp_path / "ok.uff", _xy_frf())
    bad = tmp_path / "bad.uff"
    bad.write_text(_damaged(path.read_text(), 1, how))
    line = [i for i, t in enumerate(bad.read_text().split("\n")) if t.strip() == "-1"][2] + 1
    err = refused(capsys, "lobes", *CUT, "--uff", bad, message=message)
    assert f"--uff {bad}:{line}: record 2" in err
    from machdyn.io.uff import read_uff58

    with pytest.raises(MachdynError, match=message):
        read_uff58(bad)
    with pytest.raises(MachdynError, match=message):
        read_uff(bad)


def test_uff_fuzzed_records_exit_2(capsys, tmp_path):
    """Mutants of a valid file (lines deleted, repeated, emptied, truncated, numbers
    replaced): each either reads or exits 2 with a message, never a traceback."""
    import random

    from machdyn.io.uff import write_uff

    lines = write_uff(tmp_path / "ok.uff", _xy_frf()).read_text().split("\n")
    rng = random.Random(19)
    codes = []
    for k in range(40):
        mutant = list(lines)
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(len(mutant))
            kind = rng.randrange(4)
            if kind == 0:
                del mutant[i]
            elif kind == 1:
                mutant[i] = ""
            elif kind == 2:
                mutant[i] = mutant[i][:rng.randrange(len(mutant[i]) + 1)]
            else:
                words = mutant[i].split() or ["0"]
                words[rng.randrange(len(words))] = rng.choice(["-1", "7", "1e300", "nan", "x"])
                mutant[i] = "  ".join(words)
        path = tmp_path / f"m{k}.uff"
        path.write_text("\n".join(mutant))
        code, _, err = run(capsys, "lobes", *CUT, "--uff", path, "--rpm", "8000:16000:9")
        assert code in (0, 2), err
        assert "Traceback" not in err and "Warning" not in err, err
        codes.append(code)
    assert codes.count(2) >= 10        # the mutants do get refused


def test_uff_larger_than_the_limit(capsys, tmp_path, monkeypatch, no_lobes):
    import machdyn.io.uff as uff

    path = uff.write_uff(tmp_path / "ok.uff", _xy_frf())
    monkeypatch.setattr(uff, "MAX_UFF_BYTES", path.stat().st_size - 1)
    refused(capsys, "lobes", *CUT, "--uff", path, message="more than the limit of")


def test_read_uff58_moved_to_io():
    """Analyses do not read files: the reader is machdyn.io.uff.read_uff58; the old name
    calls it."""
    import inspect

    from machdyn.analysis import chatter
    from machdyn.io import uff

    assert "pyuff" not in inspect.getsource(chatter)
    assert "pyuff" in inspect.getsource(uff.read_uff58) + inspect.getsource(uff._read_sets)
