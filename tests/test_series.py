"""fix sample/series, the time-series writer of every LAMMPS input, in small real runs.

It replaces ``fix ave/time N 1 N ... format " %.17g"`` (one flushed fprintf per value and
row) by buffered rows in the shortest exact decimal form: the numbers read back must be
the same doubles, and buffering must never lose a row that a resumed run needs.
"""
from __future__ import annotations

import numpy as np
import pytest

from analysis import seriesfile
from analysis.io import DamagedFileError
from workflow import progress
from analysis.homogeneous import load_series

HEAD = """
units lj
dimension 2
atom_style atomic
atom_modify map array sort 0 0.0
boundary p p p
region box block 0 1 0 1 -0.5 0.5
create_box 1 box
create_atoms 1 random 60 4321 box
mass 1 1.0
velocity all create 1.0 987 dist gaussian mom yes
neighbor 0.0 nsq
neigh_modify every 1000000000 delay 0 check no
comm_modify cutoff 0.0
timestep 0.5
"""
GAS = "fix gas all dsmc alpha 0.6 density 0.04 seed 5 thermostat stochastic 0.4\n"
VALUES = "c_ke c_mom[1] c_mom[5] f_gas f_gas[1] f_gas[3]"
COMPUTES = "compute ke all ke\ncompute mom all peculiar/moments frame com\n"


def test_same_doubles_as_fix_ave_time(lammps):
    """Every value (compute scalar and vector element, fix scalar and vector element) reads
    back bit for bit as fix ave/time's %.17g; two consecutive runs do not repeat a row."""
    res = lammps(HEAD + GAS + COMPUTES
                 + f"fix a all ave/time 3 1 3 {VALUES} file ave.dat format \" %.17g\"\n"
                 + f"fix s all sample/series 3 ser.dat {VALUES} flush 7\n"
                 + "run 30\nrun 30\n")
    ave, ser = res.table("ave.dat"), res.table("ser.dat")
    assert ser.shape == (21, 7)
    np.testing.assert_array_equal(ser[:, 0], np.arange(0, 61, 3))
    np.testing.assert_array_equal(ser, ave)
    assert (res.cwd / "ser.dat").read_text().splitlines()[1] == "# TimeStep " + VALUES


def test_binary_rows_are_the_doubles_of_the_text_rows(lammps):
    """format binary: one header line naming the columns, then rows of raw doubles, the
    very numbers of the text series (and of fix ave/time's %.17g); two runs, one header."""
    res = lammps(HEAD + GAS + COMPUTES
                 + f"fix t all sample/series 3 ser.dat {VALUES} flush 7\n"
                 + f"fix b all sample/series 3 ser.bin {VALUES} flush 7 format binary\n"
                 + "run 30\nrun 30\n")
    text, binary = res.table("ser.dat"), res.table("ser.bin")
    assert binary.shape == (21, 7)
    np.testing.assert_array_equal(binary, text)
    head = f"# granfluct binary series v1, rows of 7 float64 little-endian: TimeStep {VALUES}\n"
    raw = (res.cwd / "ser.bin").read_bytes()
    assert raw.startswith(head.encode()) and len(raw) == len(head) + 21 * 7 * 8
    assert seriesfile.last_row(res.cwd / "ser.bin") == list(text[-1])


def _crash_and_resume(lammps, setup, series, nsteps, restart_every, halt_at, rows_per_step=1):
    """The series of ``setup`` (the system and its fixes) + ``series`` (fix sample/series
    with a {mode} slot) over ``nsteps`` LAMMPS steps, uninterrupted; a run of it with
    restart files every ``restart_every`` steps that dies at step ``halt_at`` (fix halt ...
    error hard: no clean-up), whose kept rows are checked to end at the last restart file
    (r.1), then cut mid-row and resumed from r.1.  Returns (uninterrupted, resumed) rows."""
    ref = lammps(setup + series.format(mode="file") + f"run {nsteps}\n", name="ref")
    crash = lammps(setup + series.format(mode="file")
                   + f"restart {restart_every} r.1 r.2\nvariable s equal step\n"
                   + f"fix stop all halt 1 v_s >= {halt_at} error hard\nrun {nsteps}\n",
                   name="crash", check=False)
    assert crash.returncode != 0
    last = (halt_at // restart_every) * restart_every * rows_per_step  # the row of r.1
    assert (halt_at // restart_every) % 2 == 1, "the last restart file must be r.1"
    kept = crash.table("ser.dat")
    np.testing.assert_array_equal(kept[:, 0], np.arange(0, last + 1))
    np.testing.assert_array_equal(kept, ref.table("ser.dat")[:last + 1])
    # a killed writer may leave half a row: the resume cuts it before appending
    binary = seriesfile.binary_layout(crash.cwd / "ser.dat") is not None
    with open(crash.cwd / "ser.dat", "ab") as fh:
        fh.write(np.array([last + 1, 1.2345]).tobytes() if binary else f"{last + 1} 1.2345".encode())
    system = setup[setup.index("neighbor"):]  # after the atoms: they come from r.1
    lammps("read_restart ../crash/r.1\natom_modify sort 0 0.0\n" + system
           + series.format(mode="append").replace("ser.dat", "../crash/ser.dat")
           + f"run {nsteps} upto\n", name="resume")
    resumed = crash.table("ser.dat")
    assert np.all(np.diff(resumed[:, 0]) == 1)  # the restart step's row not written twice
    return ref.table("ser.dat"), load_series(crash.cwd / "ser.dat")


@pytest.mark.parametrize("fmt", ["text", "binary"])
def test_rows_up_to_the_last_restart_file_survive_a_crash_and_the_resume_is_exact(lammps, fmt):
    """A run that dies between restart files keeps every row up to its last restart file,
    although rows are buffered (flush 100000); a resume from that file, appending after a
    cut-short last row, gives the series of the uninterrupted run, without repeating the row
    of the restart step (a binary series: without a second header)."""
    series = ("fix s all sample/series 1 ser.dat c_mom[1] f_gas f_gas[1] flush 100000 "
              f"format {fmt} mode {{mode}}\n")
    comp = "compute mom all peculiar/moments frame com\n"
    ref, resumed = _crash_and_resume(lammps, HEAD + GAS + comp, series, 300, 50, 170)
    np.testing.assert_array_equal(resumed, ref)


def test_substep_rows_survive_a_crash_and_the_resume_is_exact(lammps):
    """The same with rows at the sub-steps of fix dsmc (substeps 4: four rows per LAMMPS
    step, numbered by sub-step); the uninterrupted series is that of four times as many
    LAMMPS steps of 1/4 the length."""
    gas = GAS.replace("stochastic 0.4", "stochastic 0.4 substeps 4")
    series = ("fix s all sample/series 1 ser.dat f_gas[6] f_gas f_gas[1] substeps gas "
              "flush 100000 mode {mode}\n")
    ref, resumed = _crash_and_resume(lammps, HEAD + gas, series, 75, 40, 45, rows_per_step=4)
    np.testing.assert_array_equal(resumed, ref)
    short = lammps(HEAD.replace("timestep 0.5", "timestep 0.125") + GAS
                   + series.format(mode="file").replace(" substeps gas", "") + "run 300\n",
                   name="short")
    np.testing.assert_array_equal(ref, short.table("ser.dat"))


BAD = [
    ("fix s all sample/series 0 f.dat c_x", "N = 0"),
    ("fix s all sample/series 5 f.dat", "expected at least N, a file and one value"),
    ("fix s all sample/series 5 f.dat c_x mode sideways", "mode = sideways"),
    ("fix s all sample/series 5 f.dat c_x flush 0", "flush = 0"),
    ("fix s all sample/series 5 f.dat c_x format csv", "format = csv is invalid, valid: text, "
     "binary"),
    ("fix s all sample/series 5 f.dat c_x format", "keyword format needs a value"),
    ("fix s all sample/series 5 f.dat c_x v_y", "argument 'v_y' is unknown"),
    ("fix s all sample/series 5 f.dat c_x[0]", "index of c_x[0]"),
    ("fix s all sample/series 5 f.dat c_x[2", "value c_x[2 is invalid"),
    ("fix s all sample/series 5 f.dat c_nope\nrun 0", "compute nope does not exist"),
    ("compute mom all peculiar/moments\nfix s all sample/series 5 f.dat c_mom[99]\nrun 0",
     "c_mom[99] is invalid, valid range is 1 to"),
    ("compute mom all peculiar/moments\nfix s all sample/series 5 f.dat c_mom\nrun 0",
     "c_mom has no global scalar"),
    ("fix s all sample/series 5 f.dat f_nope\nrun 0", "fix nope does not exist"),
    ("fix s all sample/series 1 f.dat f_g substeps", "keyword substeps needs a value"),
    ("fix s all sample/series 1 f.dat c_x substeps gas",
     "value c_x is invalid with substeps gas, valid are the outputs of fix gas only"),
    ("fix s all sample/series 1 f.dat f_gas f_other substeps gas",
     "value f_other is invalid with substeps gas"),
    ("fix s all sample/series 1 f.dat f_nope substeps nope\nrun 0",
     "substeps fix nope does not exist"),
    ("fix k all thermostat/stochastic 1.0 5\nfix s all sample/series 1 f.dat f_k substeps k\nrun 0",
     "substeps k is invalid: fix k (style thermostat/stochastic) has no sub-steps, valid is a fix "
     "dsmc with keyword density"),
]


@pytest.mark.parametrize("command, message", BAD)
def test_bad_arguments_rejected(lammps, command, message):
    res = lammps(HEAD + command + "\n", check=False)
    assert res.returncode != 0
    assert message in res.log + res.stdout, (res.log + res.stdout)[-800:]


APPEND = [
    ("text", "binary", "is not a binary series of these values (its first line is not "
     "'# granfluct binary series v1, rows of 2 float64 little-endian: TimeStep c_ke'): cannot "
     "append to it"),
    ("binary", "text", "is a binary series, not text: append to it with format binary"),
]


@pytest.mark.parametrize("first, then, message", APPEND)
def test_append_to_a_series_of_the_other_format_is_refused(lammps, first, then, message):
    """Appending never mixes the formats (nor the columns of a binary series)."""
    lammps(HEAD + "compute ke all ke\n"
           + f"fix s all sample/series 5 ../one/f.dat c_ke format {first}\nrun 10\n", name="one")
    res = lammps(HEAD + "compute ke all ke\n"
                 + f"fix s all sample/series 5 ../one/f.dat c_ke format {then} mode append\n"
                 + "run 10\n", check=False)
    assert res.returncode != 0
    assert message in res.log + res.stdout, (res.log + res.stdout)[-800:]


def test_two_ranks_write_one_series(lammps):
    """On 2 MPI ranks every rank evaluates the (reduced) values and rank 0 alone writes: one
    header, one row per sample, the numbers of the 1-rank run (to round-off of the sums)."""
    script = (HEAD + "fix heat all thermostat/stochastic 0.2 77\n" + COMPUTES
              + "fix s all sample/series 10 ser.dat c_ke c_mom[1] c_mom[5] f_heat\nrun 200\n")
    one = lammps(script, name="np1").table("ser.dat")
    two = lammps(script, name="np2", np_ranks=2)
    text = (two.cwd / "ser.dat").read_text()
    assert text.count("# TimeStep") == 1
    np.testing.assert_array_equal(two.table("ser.dat")[:, 0], np.arange(0, 201, 10))
    np.testing.assert_allclose(two.table("ser.dat"), one, rtol=1e-12)


def test_production_window_and_sample_floor_are_one_rule(tmp_path):
    """The production is the steps >= first + equilibrate_steps and <= last_step, for the
    reader (load_series cuts at last_step) and for the statistics (production); fewer than
    MIN_PRODUCTION_SAMPLES rows is a SeriesTooShortError asking for that many."""
    from analysis.estimators import SeriesTooShortError
    from analysis.homogeneous import MIN_PRODUCTION_SAMPLES, production, production_window
    from analysis.results import Derived

    steps = np.arange(100, 1100, 10)
    w = production_window(steps, 200, 900)
    np.testing.assert_array_equal(steps[w], np.arange(300, 901, 10))
    assert production_window(steps, last_step=500).sum() == 41   # lower end open
    assert production_window(steps, 0).all()
    # a resumed file (rows after the restart at step 60 written twice) and rows past the end
    rows = [(s, float(s)) for s in range(0, 80, 10)] + [(s, s + 0.5) for s in range(60, 130, 10)]
    f = tmp_path / "ser.dat"
    f.write_text("# TimeStep v\n" + "".join(f"{s} {v!r}\n" for s, v in rows))
    data = load_series(f, last_step=100)
    np.testing.assert_array_equal(data[:, 0], np.arange(0, 101, 10))
    assert data[-1, 1] == 100.5 and data[5, 1] == 50.0   # the continuation supersedes
    n = MIN_PRODUCTION_SAMPLES
    series = np.column_stack([np.arange(n + 10) * 5, np.ones(n + 10)])
    assert len(production(series, Derived(equilibrate_steps=50))) == n
    with pytest.raises(SeriesTooShortError, match=f"need >= {n}") as exc:
        production(series, Derived(equilibrate_steps=55, last_step=5 * (n + 9)))
    assert exc.value.n == n - 1 and exc.value.n_needed == n


def test_the_reader_names_what_is_wrong_with_either_format(tmp_path):
    """analysis.seriesfile on files made by hand: a text series that ends in binary bytes, a
    binary header it cannot parse, a binary series with no row yet or a part of one."""
    text = tmp_path / "text.dat"
    text.write_bytes(b"# TimeStep c_ke\n0 1.5\n5 1.25\n" + bytes(range(128, 160)))
    with pytest.raises(DamagedFileError, match="text.dat ends in binary data, not rows"):
        seriesfile.last_row(text)
    head = b"# granfluct binary series v1, rows of 2 float64 little-endian: TimeStep c_ke\n"
    binary = tmp_path / "binary.dat"
    binary.write_bytes(head + np.array([0.0, 1.5]).tobytes()[:11])  # a part of a row
    assert seriesfile.last_row(binary) is None
    with pytest.raises(DamagedFileError, match="binary.dat holds no row"):
        seriesfile.read_rows(binary)
    binary.write_bytes(head + np.array([0.0, 1.5, 5.0, 1.25]).tobytes() + b"\x01" * 9)
    np.testing.assert_array_equal(seriesfile.read_rows(binary), [[0, 1.5], [5, 1.25]])
    assert seriesfile.last_row(binary) == [5.0, 1.25]
    assert progress.read_tail(binary) == [5.0, 1.25]
    binary.write_bytes(head[:60])  # killed as it began: the start of a header, no row
    assert seriesfile.last_row(binary) is None and progress.read_tail(binary) is None
    with pytest.raises(DamagedFileError, match="binary.dat holds no row"):
        seriesfile.read_rows(binary)
    bad = tmp_path / "bad.dat"
    for wrong in (head.replace(b"float64", b"float32"), head.replace(b" c_ke", b"")):
        bad.write_bytes(wrong + np.zeros(4).tobytes())
        for read in (seriesfile.read_rows, seriesfile.last_row):
            with pytest.raises(DamagedFileError, match="bad.dat starts with a damaged "
                                                       "binary-series header"):
                read(bad)


@pytest.mark.parametrize("shift", [8, -64, 16])
def test_a_binary_series_shifted_by_whole_doubles_is_named(tmp_path, shift):
    """Bytes lost or added in the middle of a binary series shift the rows after them, so
    that a column of counts (here: always 0, or the cumulative collisions) reads as their
    steps: load_series names the file instead of taking them for a resume."""
    n = 40
    rows = np.column_stack([np.arange(n), np.linspace(90, 110, n), np.arange(n) * 25.0 + 7,
                            np.zeros(n)])
    head = (b"# granfluct binary series v1, rows of 4 float64 little-endian: TimeStep f_gas[6] "
            b"f_gas[2] f_gas[4]\n")
    path = tmp_path / "series.dat"
    raw = rows.tobytes()
    mid = 20 * 32
    raw = raw[:mid] + b"\x00" * shift + raw[mid:] if shift > 0 else raw[:mid] + raw[mid - shift:]
    path.write_bytes(head + raw)
    with pytest.raises(DamagedFileError, match="series.dat (holds a damaged row|has a gap)"):
        load_series(path)
    path.write_bytes(head + rows.tobytes())
    np.testing.assert_array_equal(load_series(path), rows)


def test_append_after_the_start_of_a_header_writes_the_file_anew(lammps):
    """A binary series that holds only the start of its header (a run killed as it began)
    has no row to keep: a resume in append mode writes it anew."""
    script = HEAD + "compute ke all ke\nfix s all sample/series 5 {f} c_ke format binary {m}\nrun 10\n"
    ref = lammps(script.format(f="f.dat", m=""), name="ref")
    cut = ref.cwd.parent / "cut.dat"
    cut.write_bytes((ref.cwd / "f.dat").read_bytes()[:30])
    again = lammps(script.format(f="../cut.dat", m="mode append"), name="again")
    assert cut.read_bytes() == (ref.cwd / "f.dat").read_bytes()
    assert again.returncode == 0


def test_series_layout_matches_every_input():
    """analysis.seriesfile.COLUMNS, the one layout of series.dat, names as many columns as
    each LAMMPS input's fix sample/series writes (the step and each c_/f_/v_ input)."""
    import re

    from analysis import seriesfile
    from workflow import paths

    inputs = sorted(p.name for p in paths.INPUTS_DIR.glob("*.in")
                    if "sample/series" in p.read_text())
    assert sorted(seriesfile.COLUMNS) == inputs and len(inputs) == 6
    for name in inputs:
        text = re.sub(r"&\s*\n", " ", (paths.INPUTS_DIR / name).read_text())
        fix = next(line.split("#")[0].split() for line in text.splitlines()
                   if len(line.split()) > 3 and line.split()[3] == "sample/series")
        values = [w for w in fix[6:] if re.match(r"^[cfv]_", w)]
        assert len(seriesfile.columns(name)) == 1 + len(values), name
