# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The files generated from the parameter declarations: write them, or say which are stale.

Each parameter of invdyn_node and invdyn_sim is declared once, in its :class:`Spec` table
(``invdyn_ros/live/settings.py``, ``invdyn_ros/sim/settings.py``); ``config/invdyn.yaml`` and the
manual's parameter tables are made from those tables. ``python -m invdyn_ros.cli.generate_docs``
rewrites them (``make generate``); ``--check`` exits 1 naming the stale ones (a test runs it).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Callable, Dict, List, Optional, Sequence

BEGIN = '<!-- BEGIN generated from {source}: python -m invdyn_ros.cli.generate_docs -->'
END = '<!-- END generated -->'
HEADER = (
    'invdyn_node (node name: inverse_dynamics): the defaults, fit for any robot; robot-specific',
    'examples are commented out (config/arm7.yaml fills them in for urdf/arm7.urdf). ROS 2',
    'parameter files are typed: write doubles as 0.0, not 0, or the node refuses to start.',
    '',
    'Generated from invdyn_ros/live/settings.py (python -m invdyn_ros.cli.generate_docs): edit',
    'the declaration there, not this file.',
)


def _node_file() -> str:
    from invdyn_ros.live.settings import parameter_file, PARAMETERS, RUNTIME
    # The launch file sets robot_description from its urdf argument: the file leaves it out.
    return parameter_file(PARAMETERS, RUNTIME, 'inverse_dynamics', HEADER,
                          commented=frozenset({'robot_description'}))


def _node_table() -> str:
    from invdyn_ros.live.settings import markdown_table, PARAMETERS, RUNTIME
    return markdown_table(PARAMETERS, RUNTIME)


def _sim_table() -> str:
    from invdyn_ros.live.settings import markdown_table
    from invdyn_ros.sim.settings import PARAMETERS, RUNTIME
    return markdown_table(PARAMETERS, RUNTIME)


FILES: Dict[str, Callable[[], str]] = {'config/invdyn.yaml': _node_file}
"""Files generated whole: path (from the repository root) → their text."""
TABLES: Dict[str, tuple] = {
    'doc/node.md': ('invdyn_ros/live/settings.py', _node_table),
    'doc/sim.md': ('invdyn_ros/sim/settings.py', _sim_table),
}
"""Pages with one generated block between BEGIN and END markers: path → (source, text)."""


def _with_block(text: str, source: str, block: str, path: str) -> str:
    begin = BEGIN.format(source=source)
    if begin not in text or END not in text:
        raise ValueError(f'{path}: no {begin!r} ... {END!r} block')
    head, rest = text.split(begin, 1)
    _, tail = rest.split(END, 1)
    return f'{head}{begin}\n{block}\n{END}{tail}'


def expected(root: Path) -> Dict[str, str]:
    """Return every generated file's text as it should be, by path from ``root``."""
    out = {path: make() for path, make in FILES.items()}
    for path, (source, make) in TABLES.items():
        out[path] = _with_block((root / path).read_text(encoding='utf-8'), source, make(), path)
    return out


def stale(root: Path) -> List[str]:
    """Return the generated files under ``root`` that differ from their declarations."""
    return [path for path, text in expected(root).items()
            if (root / path).read_text(encoding='utf-8') != text]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write the generated files (or, with --check, exit 1 naming the stale ones)."""
    p = argparse.ArgumentParser(prog='python -m invdyn_ros.cli.generate_docs',
                                description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--root', type=Path, default=Path(__file__).resolve().parents[2])
    p.add_argument('--check', action='store_true', help='only say which files are stale')
    args = p.parse_args(argv)
    if args.check:
        old = stale(args.root)
        for path in old:
            print(f'{path} is stale: run python -m invdyn_ros.cli.generate_docs', file=sys.stderr)
        return 1 if old else 0
    for path, text in expected(args.root).items():
        (args.root / path).write_text(text, encoding='utf-8')
        print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
