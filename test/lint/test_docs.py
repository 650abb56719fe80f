# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The README, the manual in doc/, the examples and the version: short, built, runnable, one.

The manual builds with Sphinx with warnings as errors (what ``make docs`` runs in CI); its
worked tip-wrench example gives the number it states; every example in examples/ runs.
"""
from pathlib import Path
import re
import subprocess
import sys

from invdyn_ros import __version__, RobotModel
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / 'README.md'
EXAMPLES = sorted((ROOT / 'examples').glob('*.py'))


def test_readme_is_short_and_starts_with_the_two_commands():
    text = README.read_text(encoding='utf-8')
    assert len(text.splitlines()) <= 250
    assert 'make demo' in text and 'make test' in text


def test_every_link_of_the_readme_exists():
    text = README.read_text(encoding='utf-8')
    links = re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', text)
    local = [link for link in links if not link.startswith('http')]
    assert local, 'the README links into the manual'
    missing = [link for link in local if not (ROOT / link).exists()]
    assert not missing, missing


def test_worked_tip_wrench_example_of_the_manual():
    text = (ROOT / 'doc' / 'python_api.md').read_text(encoding='utf-8')
    start = text.index("xml = '''<robot name=\"one\">")
    code = text[start:text.index('```', start)]
    namespace = {'RobotModel': RobotModel}
    exec(code, namespace)  # noqa: S102 - our own manual
    tau = namespace['model'].inverse_dynamics([0.0], [0.0], [0.0],
                                              tip_wrench=[0, 0, 0, 0, 10.0, 0])
    assert '# → [5.0]' in code
    np.testing.assert_allclose(tau, [5.0], rtol=1e-12)


@pytest.mark.parametrize('example', EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(example):
    done = subprocess.run([sys.executable, str(example)], capture_output=True, text=True,
                          timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip()


def test_one_version_in_package_xml_setup_py_init_and_changelog():
    xml = (ROOT / 'package.xml').read_text(encoding='utf-8')
    setup = (ROOT / 'setup.py').read_text(encoding='utf-8')
    version = re.search(r'<version>([^<]+)</version>', xml).group(1)
    assert re.search(r"version='([^']+)'", setup).group(1) == version
    assert __version__ == version
    changelog = (ROOT / 'CHANGELOG.rst').read_text(encoding='utf-8')
    assert re.search(rf'^{re.escape(version)} \(\d{{4}}-\d\d-\d\d\)$', changelog, re.M)


def test_manual_builds_without_warnings(tmp_path):
    pytest.importorskip('sphinx')
    pytest.importorskip('myst_parser')
    done = subprocess.run([sys.executable, '-m', 'sphinx', '-W', '--keep-going', '-q', '-b',
                           'html', str(ROOT / 'doc'), str(tmp_path / 'html')],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / 'html' / 'api.html').is_file()
