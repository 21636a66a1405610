"""The installed package: one namespace, honest metadata."""
import importlib.metadata
import subprocess
import sys


def _python(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=60)


def test_one_namespace(tmp_path):
    """granfluct.workflow and granfluct.analysis import; the bare folder names do not."""
    ok = _python("import granfluct; print(granfluct.workflow.__name__, granfluct.analysis.__name__)",
                 tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.split() == ["granfluct.workflow", "granfluct.analysis"]
    for name in ("workflow", "analysis"):
        bad = _python(f"import {name}", tmp_path)
        assert bad.returncode != 0 and f"No module named '{name}'" in bad.stderr


def test_metadata_declares_dependencies():
    meta = importlib.metadata.metadata("granfluct")
    assert meta["Requires-Python"] == ">=3.11"  # tomllib
    required = {r.split(">")[0].split("<")[0].split("=")[0].strip().lower()
                for r in importlib.metadata.requires("granfluct") if "extra" not in r}
    assert {"lammps", "mpi4py", "numpy", "scipy", "mdanalysis", "h5py", "matplotlib"} <= required
    import granfluct
    assert granfluct.__version__ == meta["Version"]


def test_plugin_binary_names_no_path_of_this_checkout():
    """The plugin embeds no path of the checkout or of its venv (no rpath, FLERR relative),
    so that every checkout of the same sources builds the same binary, whose hash enters
    the run keys: a run resumes in another checkout."""
    from granfluct.workflow import paths

    data = paths.plugin_path().read_bytes()
    root = str(paths.REPO_ROOT.resolve()).encode()
    assert root not in data
    assert str(paths.REPO_ROOT).encode() not in data
