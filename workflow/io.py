"""File writing and reading for the workflow: the one implementation lives in analysis.io
(analysis/ does not import workflow/)."""
from analysis.io import (  # noqa: F401
    MARK, DamagedFileError, FILE_MODE, UnsafePathError, atomic_copy, atomic_write_json,
    atomic_write_text, describe_os_error, directory_problem, file_seal, json_clean, json_digest,
    json_ready, make_directory, open_no_follow, read_json, seal_problem, write_atomic)
