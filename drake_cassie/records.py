"""Records and configs on disk: JSON written atomically, typed YAML read.

``write_json_atomic(path, data)`` writes ``data`` to a temporary file beside
``path`` (named with the process id, so parallel workers never share one)
and renames it into place, so an interrupted run leaves either the old file
or the new one, never half of one. ``json_value`` turns numpy values into
strict JSON; ``load_typed_yaml`` reads a config file into its dataclass.
"""

import json
import math
import os
from pathlib import Path

import numpy as np


def json_value(value):
    """Plain JSON types: numpy arrays and scalars converted, complex as [re, im], NaN and
    inf as None (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_value(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_value(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    return value


def complex_list(values) -> list:
    """Complex numbers as [[re, im], ...]."""
    return [[float(v.real), float(v.imag)] for v in np.asarray(values, dtype=complex)]


def load_typed_yaml(path, schema, what: str, error: type = ValueError):
    """``schema`` read from the YAML file ``path`` with Drake's ``yaml_load_typed``
    (unknown keys are errors) and validated (``.validate()``); a missing or malformed
    file raises ``error`` with one line naming the file (``what`` says what it is)."""
    from pydrake.common.yaml import yaml_load_typed
    path = Path(path)
    if not path.is_file():
        raise error(f"{what} {path} does not exist")
    try:
        value = yaml_load_typed(schema=schema, filename=str(path))
    except RuntimeError as exception:
        raise error(f"{what} {path}: {exception}") from None
    value.validate()
    return value


def write_json_atomic(path, data) -> None:
    """``json.dumps(data, indent=1)`` to ``path``, atomically; makes the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)
