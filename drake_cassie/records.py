"""Run records on disk: a JSON file written atomically.

``write_json_atomic(path, data)`` writes ``data`` to a temporary file beside
``path`` (named with the process id, so parallel workers never share one)
and renames it into place, so an interrupted run leaves either the old file
or the new one, never half of one.
"""

import json
import os
from pathlib import Path


def write_json_atomic(path, data) -> None:
    """``json.dumps(data, indent=1)`` to ``path``, atomically; makes the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)
