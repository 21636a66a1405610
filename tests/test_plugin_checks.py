"""What the plugin checks about its input, in small real LAMMPS runs.

Every style refuses units other than lj; every restart record carries a header (layout,
size, atom count, src_fix/granfluct_checks.h) that the fix checks before it reads its state.
Wrong records are made by patching a real restart file: LAMMPS stores a fix's record after
its ID and style, each as an int length (with the NUL) and the characters, then the
record's size int (Modify::write_restart).
"""
from __future__ import annotations

import struct

import pytest

from conftest import run_lammps

MAGIC = 0x67660000  # granfluct_checks.h: RECORD_MAGIC
HEADER = struct.Struct("<iiq")  # layout, size, natoms

# every style of the plugin: its definition (sample/series samples a compute of LAMMPS)
STYLES = {
    "dsmc": "fix gas all dsmc alpha 0.5 density 0.1 seed 3",
    "thermostat/stochastic": "fix kick all thermostat/stochastic 1.0 5",
    "thermostat/gaussian": "fix drag all thermostat/gaussian 0.1",
    "wall/vibrating": "fix wall all wall/vibrating xlo sawtooth 1",
    "sample/series": "compute ke all ke\nfix ser all sample/series 1 ser.dat c_ke",
    "peculiar/moments": "compute m all peculiar/moments",
}
RESTART = [s for s in STYLES if s != "peculiar/moments"]  # the styles with a restart record
# each style's restart layout (the RESTART_LAYOUT of its header): 2 for the exact sums,
# 4 for fix dsmc's substeps K and samples M, 2 for the seal of sample/series's file
LAYOUT = {"dsmc": 4, "thermostat/stochastic": 2, "thermostat/gaussian": 2, "wall/vibrating": 2,
          "sample/series": 2}
N = 60

SYSTEM = """units {units}
boundary f p p
atom_modify map array sort 0 0.0
region box block 0 10 0 10 0 10
create_box 1 box
create_atoms 1 random {n} 4321 box
mass 1 1.0
velocity all create 1.0 987 dist gaussian mom yes
"""


def _fails_with(res, message):
    assert res.returncode != 0, "LAMMPS accepted it"
    assert message in res.log + res.stdout, (res.log + res.stdout)[-800:]


@pytest.mark.parametrize("units", ["real", "metal", "lj"])
@pytest.mark.parametrize("style", list(STYLES))
def test_units_other_than_lj_refused(lammps, style, units):
    res = lammps(SYSTEM.format(units=units, n=N) + STYLES[style] + "\nrun 0\n", check=False)
    if units == "lj":  # the same input is fine in units lj
        assert res.returncode == 0, res.log[-800:]
        return
    kind = "Compute" if style == "peculiar/moments" else "Fix"
    _fails_with(res, f"{kind} {style}: units {units} is not supported: this style assumes "
                     "units lj (m = sigma = k_B = 1)")


# ---------------------------------------------------------------------------
# restart records

@pytest.fixture(scope="module")
def restart_file(tmp_path_factory):
    """A restart file of N atoms with a record of every style that writes one."""
    cwd = tmp_path_factory.mktemp("write")
    script = SYSTEM.format(units="lj", n=N) + "\n".join(STYLES[s] for s in RESTART)
    run_lammps(cwd, script + "\nrun 20\nwrite_restart r.rst\n")
    return cwd / "r.rst"


def _fix_id(style: str) -> str:
    return STYLES[style].split("\n")[-1].split()[1]


def _record(data: bytes, style: str) -> int:
    """Offset of the record of the fix defined for ``style`` (after LAMMPS's size int)."""
    key = b"".join(struct.pack("<i", len(s) + 1) + s.encode() + b"\0"
                   for s in (_fix_id(style), style))
    assert data.count(key) == 1, f"the record of {style} not found once in the restart file"
    return data.index(key) + len(key) + 4


def _read_back(lammps, rst, style, before=""):
    """Read ``rst``, run ``before``, define the fix of ``style`` (it picks up its record)."""
    return lammps(f"read_restart {rst}\n{before}{STYLES[style]}\nrun 0\n", name="read",
                  check=False)


def _load(restart_file, style):
    """The file's bytes, the offset of the record of ``style`` and LAMMPS's size int of it."""
    data = bytearray(restart_file.read_bytes())
    at = _record(data, style)
    return data, at, struct.unpack_from("<i", data, at - 4)[0]


def _write(tmp_path, data):
    out = tmp_path / "patched.rst"
    out.write_bytes(data)
    return out


@pytest.mark.parametrize("style", RESTART)
def test_record_accepted_unchanged(lammps, restart_file, style):
    """Control: the file as written is read back and the record taken up."""
    res = _read_back(lammps, restart_file, style)
    assert res.returncode == 0, res.log[-800:]
    assert ("Resetting global fix info from restart file:\n"
            f"  fix style: {style}, fix ID: {_fix_id(style)}\n") in res.log


@pytest.mark.parametrize("which", ["newer", "previous", "older"])
@pytest.mark.parametrize("style", RESTART)
def test_record_of_another_layout_refused(lammps, restart_file, tmp_path, style, which):
    """A record of the next layout, of the previous one (layout 1 of the exact-sum styles:
    doubles before the exact sums), or one as written before the header (the same doubles
    alone)."""
    layout = LAYOUT[style]
    if which == "previous" and layout == 1:
        pytest.skip("no previous layout")
    data, at, size = _load(restart_file, style)
    if which == "older":
        data[at - 4:at + HEADER.size] = struct.pack("<i", size - HEADER.size)
        found = "none (no granfluct header)"
    else:
        found = layout + 1 if which == "newer" else layout - 1
        data[at:at + 4] = struct.pack("<i", MAGIC + found)
    res = _read_back(lammps, _write(tmp_path, data), style)
    _fails_with(res, f"Fix {style}: restart record layout {found}, this build reads layout "
                     f"{layout}: the restart file was written by another version of granfluct")


@pytest.mark.parametrize("style", RESTART)
def test_record_of_another_size_refused(lammps, restart_file, tmp_path, style):
    """A record one double longer, read by LAMMPS as such (its size int and the header's
    agree), with this build's layout number."""
    data, at, size = _load(restart_file, style)
    layout, inner, natoms = HEADER.unpack_from(data, at)
    assert inner == size  # the header repeats LAMMPS's size int
    data[at + size:at + size] = struct.pack("<d", 0.0)
    data[at - 4:at + HEADER.size] = struct.pack("<i", size + 8) + HEADER.pack(layout, size + 8,
                                                                              natoms)
    res = _read_back(lammps, _write(tmp_path, data), style)
    _fails_with(res, f"Fix {style}: restart record of {size + 8} bytes, expected {size} "
                     f"(layout {LAYOUT[style]})")


@pytest.mark.parametrize("change, count", [
    ("group few id <= 10\ndelete_atoms group few\n", N - 10),
    ("create_atoms 1 random 7 99 NULL\n", N + 7),
])
@pytest.mark.parametrize("style", RESTART)
def test_record_of_another_system_refused(lammps, restart_file, style, change, count):
    """Atoms deleted or created between read_restart and the fix that takes up its record."""
    res = _read_back(lammps, restart_file, style, before=change)
    _fails_with(res, f"Fix {style}: restart record written with {N} atoms, the system has "
                     f"{count}")


def test_record_of_two_ranks_read_on_one(lammps):
    """The header's atom count is the whole system's, not the writing rank's share."""
    fixes = "\n".join(STYLES[s] for s in RESTART if s != "dsmc")  # dsmc runs on one rank
    two = lammps(SYSTEM.format(units="lj", n=N) + fixes + "\nrun 20\nwrite_restart r.rst\n",
                 name="two", np_ranks=2)
    res = lammps(f"read_restart {two.cwd / 'r.rst'}\n{fixes}\nrun 0\n", name="one")
    assert res.log.count("Resetting global fix info from restart file") == len(RESTART) - 1
