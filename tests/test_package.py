"""The installed packages (granfluct, workflow, analysis: each its folder), honest metadata."""
import importlib.metadata
import subprocess
import sys
from pathlib import Path


def _python(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=60)


def test_packages_are_their_folders(tmp_path):
    """Outside the tree, granfluct, workflow and analysis import from their folders of this
    tree (no remapping), and the API names resolve."""
    from workflow import paths

    ok = _python("import granfluct, workflow, analysis; print(granfluct.__file__, "
                 "workflow.__file__, analysis.__file__, granfluct.run.__module__)", tmp_path)
    assert ok.returncode == 0, ok.stderr
    files = ok.stdout.split()
    root = paths.REPO_ROOT.resolve()
    for name, file in zip(("granfluct", "workflow", "analysis"), files):
        assert Path(file).resolve() == root / name / "__init__.py"
    assert files[3] == "workflow.api"


def test_analysis_imports_no_workflow():
    """analysis/ depends on nothing of workflow/ (ARCHITECTURE.md): no module of it imports it."""
    import ast
    from workflow import paths

    for py in sorted((paths.REPO_ROOT / "analysis").glob("*.py")):
        tree = ast.parse(py.read_text())
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.split(".")[0] in ("workflow", "granfluct") for n in names), py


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
    from workflow import paths

    data = paths.plugin_path().read_bytes()
    root = str(paths.REPO_ROOT.resolve()).encode()
    assert root not in data
    assert str(paths.REPO_ROOT).encode() not in data
