"""Records and configs on disk: runs and JSON written atomically, typed YAML read.

Every file is written to a temporary name beside its destination (with the
process id, so parallel workers never share one) and renamed into place, so
an interrupted run leaves either the old file or the new one, never half of
one: ``write_bytes_atomic``, ``write_json_atomic``, ``write_npz_atomic``.

**The run record** (identification, evaluation, comparison, navigation,
campaign and footstep runs): ``<stem>.npz`` holds the run's arrays and
``<stem>.json`` its sidecar, written last, so a sidecar on disk marks a
finished run (``run_finished``) and a rerun skips it. ``run_sidecar`` gives
every sidecar the same head (actor and its checksum, seed, config, wall
time, outcome) and ``write_run`` stamps it with the record format, the
package version and the time it was written.

``json_value`` turns numpy values into strict JSON; ``load_typed_yaml``
reads a config file into its dataclass; ``exclusive(path)`` serialises the
read-modify-write of a record several processes add to.
"""

import contextlib
import dataclasses
import datetime
import fcntl
import io
import json
import math
import os
from pathlib import Path

import numpy as np

RUN_FORMAT = "drake_cassie.run"
RUN_FORMAT_VERSION = 1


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
        unknown = _unknown_fields(path, schema)
        raise error(f"{what} {path}: {unknown or exception}") from None
    value.validate()
    return value


def _unknown_fields(path: Path, schema) -> str | None:
    """'unknown field(s) ... at <where>; valid fields there: [...]' for the first mapping of
    the YAML file whose keys its dataclass does not have, or None."""
    import typing
    from pydrake.common.yaml import yaml_load_file
    try:
        data = yaml_load_file(str(path))
    except Exception:  # a file Drake could not parse: its own message stands
        return None

    def walk(data, schema, where):
        if not (dataclasses.is_dataclass(schema) and isinstance(data, dict)):
            return None
        fields = {f.name for f in dataclasses.fields(schema)}
        unknown = sorted(set(data) - fields)
        if unknown:
            place = f" in '{where}'" if where else ""
            return f"unknown field(s) {unknown}{place}; valid fields there: {sorted(fields)}"
        hints = typing.get_type_hints(schema)
        for key, value in data.items():
            found = walk(value, hints.get(key), f"{where}.{key}" if where else key)
            if found:
                return found
        return None

    try:
        return walk(data, schema, "")
    except (NameError, TypeError):  # unresolvable annotations: Drake's message stands
        return None


def write_bytes_atomic(path, data: bytes) -> None:
    """``data`` to ``path``, atomically; makes the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


@contextlib.contextmanager
def exclusive(path):
    """Hold an exclusive lock (``<path>.lock``, advisory ``flock``) while the block runs,
    so processes that update the record at ``path`` do it one at a time."""
    lock = Path(str(path) + ".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def write_json_atomic(path, data) -> None:
    """``json.dumps(data, indent=1)`` to ``path``, atomically; makes the parent folder."""
    write_bytes_atomic(path, (json.dumps(data, indent=1) + "\n").encode())


def write_npz_atomic(path, arrays: dict, *, compressed: bool = False) -> None:
    """``arrays`` (name -> array) as an ``.npz`` file at ``path``, atomically."""
    buffer = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buffer, **arrays)
    write_bytes_atomic(path, buffer.getvalue())


def write_torch_atomic(path, state) -> None:
    """``torch.save(state)`` to ``path``, atomically (read back with ``weights_only=True``)."""
    import torch
    buffer = io.BytesIO()
    torch.save(state, buffer)
    write_bytes_atomic(path, buffer.getvalue())


def package_version() -> str:
    from drake_cassie import __version__
    return __version__


def run_sidecar(*, actor: str, actor_sha256: str | None, seed: int | None, config,
                wall_time: float, outcome: str, **fields) -> dict:
    """The common head of a run's sidecar, then the run's own ``fields``.

    ``config``: what the run was asked to do (JSON-able); ``outcome``: one line
    (``completed``, ``fell at t = 3.20 s: <reason>``, ...); ``wall_time`` in s."""
    if not isinstance(outcome, str) or not outcome:
        raise ValueError(f"a run's outcome must be a non-empty line of text; got {outcome!r}")
    return {"actor": actor, "actor_sha256": actor_sha256, "seed": seed,
            "config": json_value(config), "wall_time": float(wall_time),
            "outcome": outcome, **json_value(fields)}


def _run_paths(stem) -> tuple[Path, Path]:
    stem = Path(stem)
    return stem.with_name(stem.name + ".npz"), stem.with_name(stem.name + ".json")


def run_finished(stem) -> bool:
    """Whether the run at ``stem`` has its sidecar (written last) on disk."""
    return _run_paths(stem)[1].is_file()


def write_run(stem, arrays: dict, sidecar: dict, *, compressed: bool = False) -> None:
    """The run record ``stem``.npz (``arrays``) then ``stem``.json (``sidecar``, stamped)."""
    arrays_path, sidecar_path = _run_paths(stem)
    write_npz_atomic(arrays_path, arrays, compressed=compressed)
    stamp = {"format": RUN_FORMAT, "version": RUN_FORMAT_VERSION,
             "package_version": package_version(),
             "written_at": datetime.datetime.now(datetime.timezone.utc).isoformat(
                 timespec="seconds")}
    write_json_atomic(sidecar_path, {"record": stamp, **sidecar})


def read_run_sidecar(stem) -> dict:
    """The sidecar of the run record at ``stem``, without its stamp (no arrays read)."""
    sidecar = json.loads(_run_paths(stem)[1].read_text())
    sidecar.pop("record", None)
    return sidecar


def read_run(stem) -> tuple[dict, dict]:
    """``(arrays, sidecar)`` of the run record at ``stem`` (sidecar without its stamp)."""
    arrays_path = _run_paths(stem)[0]
    sidecar = read_run_sidecar(stem)
    with np.load(arrays_path) as data:
        arrays = {name: data[name] for name in data.files}
    return arrays, sidecar
