# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""Sphinx configuration of the invdyn_ros manual (``make docs``; rosdoc2 reads it too)."""
from pathlib import Path
import re
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

project = 'invdyn_ros'
author = 'invdyn_ros maintainers'
copyright = '2026, invdyn_ros maintainers'  # noqa: A001 - the name Sphinx reads
# One version, package.xml's (test/lint/test_version.py checks setup.py and __init__ agree).
release = re.search(r'<version>([^<]+)</version>',
                    (ROOT / 'package.xml').read_text(encoding='utf-8')).group(1)
version = release

extensions = ['myst_parser', 'sphinx.ext.autodoc']
source_suffix = {'.rst': 'restructuredtext', '.md': 'markdown'}
exclude_patterns = ['_build']
myst_heading_anchors = 4
myst_enable_extensions = ['dollarmath']

autodoc_typehints = 'description'
autodoc_member_order = 'bysource'
autodoc_default_options = {'members': True, 'show-inheritance': True}

html_theme = 'furo'
html_title = f'invdyn_ros {release}'
