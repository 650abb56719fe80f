# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The package's layers as doc/architecture.md draws them: who imports whom, no cycles, rclpy's place.

Imports are read from the source (ast), at module level and inside functions alike, so a lazy
import cannot hide a layering break or a circle.
"""
import ast
from pathlib import Path
import subprocess
import sys
from typing import Dict, Set

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / 'invdyn_ros'

# Rank of each layer: a module may import from its own layer and from lower ranks only. node and
# bag share a rank but may not import each other; sim sits above both (it declares its
# parameters as the node does and drives the recorder and identification in its loop).
RANK = {'errors': 0, 'core': 1, 'description': 2, 'live': 3, 'node': 4, 'bag': 4, 'sim': 5,
        'cli': 6}
SIDEWAYS = {('node', 'bag'), ('bag', 'node')}
# The one import against the grain, on purpose: RobotModel.from_urdf_string/_file (the public
# constructors) hand the text to the description layer, which builds the model from the class it
# is given (and reads the URDF's dynamics tags when asked). Lazy imports inside those methods,
# so the core loads without them.
ALLOWED_UPWARD = {('invdyn_ros.core.model', 'invdyn_ros.description.urdf'),
                  ('invdyn_ros.core.model', 'invdyn_ros.description.parameters')}
RCLPY_ALLOWED = ('invdyn_ros.node', 'invdyn_ros.cli', 'invdyn_ros.bag.bagio.player',
                 'invdyn_ros.bag.bagio.recorder', 'invdyn_ros.bag.bagio.ros',
                 'invdyn_ros.sim.node', 'invdyn_ros.sim.loop')
HEAVY = ('rclpy', 'rosbags', 'mcap', 'matplotlib', 'mujoco')


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def _imports(path: Path, name: str) -> Set[str]:
    """Return every module ``path`` imports (absolute names), wherever the import statement is."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parent = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(parent + ([base] if base else []))
            found.add(base)
            # `from invdyn_ros.core import model` imports the module invdyn_ros.core.model.
            found.update(f'{base}.{alias.name}' for alias in node.names)
    return found


def _graph(root: Path, top: str) -> Dict[str, Set[str]]:
    mods = {_module_name(p, root): p for p in (root / top).rglob('*.py')}
    return {name: {m for m in _imports(path, name) if m in mods} for name, path in mods.items()}


GRAPH = _graph(ROOT, 'invdyn_ros')


def _layer(module: str) -> str:
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else 'errors'


def test_layers_import_only_downwards():
    bad = []
    for module, deps in GRAPH.items():
        if module == 'invdyn_ros':
            continue  # the package's own lazy re-exports
        for dep in deps:
            if dep == 'invdyn_ros' or (module, dep) in ALLOWED_UPWARD:
                continue
            src, dst = _layer(module), _layer(dep)
            if RANK[dst] > RANK[src] or (src, dst) in SIDEWAYS:
                bad.append(f'{module} ({src}) imports {dep} ({dst})')
    assert not bad, '\n'.join(sorted(bad))


def _cycles(graph: Dict[str, Set[str]]) -> list:
    """Return the strongly connected components of more than one module (Tarjan)."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: list = []
    on_stack: Set[str] = set()
    out = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _without_ancestors(graph: Dict[str, Set[str]]) -> Dict[str, Set[str]]:
    # `from invdyn_ros.bag.bagio import msgs` inside invdyn_ros.bag.bagio names its own package,
    # which Python has begun to import before any of its modules: not a circle. An edge into any
    # other package's __init__ (which imports its modules) stays.
    return {m: {d for d in deps if not m.startswith(d + '.')} for m, deps in graph.items()}


def test_no_import_circles_in_the_package():
    assert _cycles(_without_ancestors(GRAPH)) == []


def test_no_import_circles_in_the_tools():
    tools = _without_ancestors(_graph(ROOT, 'tools'))
    assert _cycles(tools) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}) == [['a', 'b', 'c']]


def test_rclpy_and_bag_libraries_only_where_the_readme_says():
    bad = []
    for module in GRAPH:
        path = PACKAGE.parent / (module.replace('.', '/') + '.py')
        if not path.exists():
            path = PACKAGE.parent / module.replace('.', '/') / '__init__.py'
        for dep in _imports(path, module):
            top = dep.split('.')[0]
            if top == 'rclpy' and not module.startswith(RCLPY_ALLOWED):
                bad.append(f'{module} imports {dep}')
            if top in HEAVY and RANK[_layer(module)] <= RANK['live']:
                bad.append(f'{module} ({_layer(module)}) imports {dep}')
            if top == 'mujoco' and _layer(module) != 'sim':
                bad.append(f'{module} imports {dep} (only the sim may)')
    assert not bad, '\n'.join(sorted(bad))


@pytest.mark.parametrize('module', ['invdyn_ros.errors', 'invdyn_ros.description.urdf',
                                    'invdyn_ros.live.settings', 'invdyn_ros.live.feedforward',
                                    'invdyn_ros.live.observer',
                                    'invdyn_ros'])
def test_light_modules_load_neither_numba_nor_rclpy(module):
    code = (f'import sys, {module}\n'
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "rclpy"))\n'
            'assert not bad, bad\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
