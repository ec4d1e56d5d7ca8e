"""Run one of the repository's benchmark scripts (``benchmarks/benchmark_<name>.py``).

    drake-cassie benchmark <name> [its options]     e.g.  drake-cassie benchmark leg_contact
    drake-cassie benchmark --list

Benchmarks print speed and accuracy figures (run them on idle cores); they
live beside the package, in the checkout's ``benchmarks/`` folder, and some
need an extra (``pip install -e ".[benchmark]"``, ``".[scale]"``): each says
which when it is missing.
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

from drake_cassie.paths import REPOSITORY_ROOT

BENCHMARKS_DIR = REPOSITORY_ROOT / "benchmarks"
PREFIX = "benchmark_"


def available(directory: Path = BENCHMARKS_DIR) -> list[str]:
    """Names of the benchmark scripts in ``directory`` (``benchmark_<name>.py``)."""
    return sorted(p.stem[len(PREFIX):] for p in directory.glob(f"{PREFIX}*.py"))


def main(argv=None, directory: Path = BENCHMARKS_DIR) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    names = available(directory)
    prog = "drake-cassie benchmark"
    if not names:
        print(f"{prog}: error: no benchmark scripts in {directory} (the benchmarks ship with "
              f"the repository checkout, not the installed package)", file=sys.stderr)
        return 2
    if not argv or argv[0] in ("-h", "--help", "--list"):
        print(__doc__.strip().splitlines()[0])
        print(f"usage: {prog} <name> [its options]; names: {', '.join(names)}")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in names:
        print(f"{prog}: error: unknown benchmark {name!r}. Valid names are: {names}",
              file=sys.stderr)
        return 2
    script = directory / f"{PREFIX}{name}.py"
    saved = sys.argv
    sys.argv = [str(script), *rest]  # run_path names the script in argv[0] anyway
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as exit_:
        code = exit_.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    finally:
        sys.argv = saved
    return 0
