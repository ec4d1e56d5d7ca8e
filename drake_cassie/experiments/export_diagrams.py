"""Write the project's system diagrams to diagrams/ as Graphviz .dot and .svg.

    python -m drake_cassie.experiments.export_diagrams [--output diagrams]

Each diagram is built by its Make* builder, drawn with Drake's
``GetGraphvizString`` and rendered with Graphviz ``dot`` (which must be on
PATH: ``apt-get install graphviz``).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path

from pydrake.systems.framework import Diagram

from drake_cassie.paths import DIAGRAMS_DIR


def write_diagram(diagram: Diagram, stem: Path, *, max_depth: int = 1) -> tuple[Path, Path]:
    """Write ``stem``.dot and ``stem``.svg of ``diagram``; returns both paths."""
    dot_path, svg_path = stem.with_suffix(".dot"), stem.with_suffix(".svg")
    stem.parent.mkdir(parents=True, exist_ok=True)
    dot_path.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    dot = shutil.which("dot")
    if dot is None:
        raise FileNotFoundError("Graphviz 'dot' is not on PATH; install graphviz to render "
                                f"{svg_path.name}")
    subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
    return dot_path, svg_path


def diagram_builders():
    """Name -> zero-argument function returning a Diagram, for every shipped diagram."""
    from drake_cassie.diagrams import MakeStandingDiagram
    return {"cassie_standing": lambda: MakeStandingDiagram().diagram}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--output", type=Path, default=DIAGRAMS_DIR)
    args = parser.parse_args(argv)
    for name, build in diagram_builders().items():
        for path in write_diagram(build(), args.output / name):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
