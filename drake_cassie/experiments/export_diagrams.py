"""Write the project's system diagrams to diagrams/ as Graphviz .dot and .svg.

    python -m drake_cassie.experiments.export_diagrams [--output diagrams]

Each diagram is built by its Make* builder, drawn with Drake's
``GetGraphvizString`` and rendered with Graphviz ``dot`` (which must be on
PATH: ``apt-get install graphviz``).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
from pathlib import Path

from pydrake.systems.framework import Diagram

from drake_cassie.paths import DIAGRAMS_DIR


def stable_node_names(dot: str) -> str:
    """Renumber Drake's per-process system ids by first appearance.

    The ids (in node names ``s177``, clusters ``cluster177diagram`` and the
    graph name ``_177``) differ between runs, which made every regenerated
    .dot a diff; the same id gets the same new number everywhere, and
    edges are listed in sorted order.
    """
    mapping: dict[str, str] = {}

    def rename(match: re.Match) -> str:
        number = mapping.setdefault(match.group(2), str(len(mapping)))
        return match.group(1) + number

    renamed = re.sub(r"(digraph _|\bclusters?|\bs)(\d+)", rename, dot)
    # Drake lists connections in a run-dependent order: sort each block of edges.
    lines, block, out = renamed.split("\n"), [], []
    for line in lines + [""]:
        if " -> " in line:
            block.append(line)
            continue
        out.extend(sorted(block))
        block = []
        out.append(line)
    return "\n".join(out[:-1])


def write_diagram(diagram: Diagram, stem: Path, *, max_depth: int = 1) -> tuple[Path, Path]:
    """Write ``stem``.dot and ``stem``.svg of ``diagram``; returns both paths."""
    dot_path, svg_path = stem.with_suffix(".dot"), stem.with_suffix(".svg")
    stem.parent.mkdir(parents=True, exist_ok=True)
    dot_path.write_text(stable_node_names(diagram.GetGraphvizString(max_depth=max_depth)))
    dot = shutil.which("dot")
    if dot is None:
        raise FileNotFoundError("Graphviz 'dot' is not on PATH; install graphviz to render "
                                f"{svg_path.name}")
    subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
    return dot_path, svg_path


def diagram_builders():
    """Name -> (zero-argument function returning a Diagram, max depth), per shipped diagram."""
    import numpy as np

    from drake_cassie.control.walking import WalkingController, walking_cassie_config
    from drake_cassie.diagrams import MakeCassieWalker, MakeStandingDiagram
    from drake_cassie.navigation.diagram import MakeNavigationDiagram, NavigationConfig
    from drake_cassie.navigation.scenario import PAPER_ARCH_SCENARIO_FILE, load_scenario
    from drake_cassie.sysid.model import load_paper_cnn_model

    def navigation():
        return MakeNavigationDiagram(load_scenario(PAPER_ARCH_SCENARIO_FILE),
                                     load_paper_cnn_model(), NavigationConfig(log_signals=False),
                                     generator=np.random.default_rng(0))

    from drake_cassie import walkers
    from drake_cassie.paths import DEFAULT_POLICY_MODEL_FILE, DEFAULT_POLICY_SPEC
    policy = walkers.parse_walker_spec(DEFAULT_POLICY_SPEC)

    def navigation_cassie():
        config = NavigationConfig(log_signals=False, measurement_noise_std=None)
        return MakeNavigationDiagram(
            load_scenario(PAPER_ARCH_SCENARIO_FILE),
            walkers.load_walker_model(DEFAULT_POLICY_MODEL_FILE), config,
            walker_factory=walkers.MakeWalkerFactory(policy))

    return {
        "cassie_standing": (lambda: MakeStandingDiagram().diagram, 1),
        "cassie_walking_policy": (lambda: walkers.MakeWalker(policy), 1),
        "closed_loop_beside_surrogate": (lambda: walkers.MakeSideBySideDiagram(policy), 1),
        "navigation_cassie": (navigation_cassie, 1),
        "navigation_cassie_detailed": (navigation_cassie, 2),
        "cassie_walking_expert": (lambda: MakeCassieWalker(
            walking_cassie_config(), WalkingController, name="cassie_walking_expert",
            actor_name="walking_controller").diagram, 1),
        "navigation": (navigation, 1),
        "navigation_detailed": (navigation, 2),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--output", type=Path, default=DIAGRAMS_DIR)
    args = parser.parse_args(argv)
    for name, (build, depth) in diagram_builders().items():
        for path in write_diagram(build(), args.output / name, max_depth=depth):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
