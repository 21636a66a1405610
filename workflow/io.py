"""Crash-safe file writing for the workflow: the one implementation lives in analysis.io
(analysis/ does not import workflow/)."""
from granfluct.analysis.io import (  # noqa: F401
    DamagedFileError, FILE_MODE, json_ready, atomic_write_json, atomic_write_text, read_json)
