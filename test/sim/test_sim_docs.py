# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The README's table of invdyn_sim's parameters is the one its declaration generates."""
from pathlib import Path

from invdyn_ros.live.settings import markdown_table
from invdyn_ros.sim.settings import PARAMETERS, RUNTIME

README = Path(__file__).resolve().parents[2] / 'README.md'


def test_readme_parameter_table_is_generated_from_the_declaration():
    table = markdown_table(PARAMETERS, RUNTIME)
    assert table in README.read_text(encoding='utf-8'), (
        'README.md: the invdyn_sim parameter table is stale; paste the output of\n'
        "python -c 'from invdyn_ros.live.settings import markdown_table; from "
        'invdyn_ros.sim.settings import PARAMETERS, RUNTIME; '
        "print(markdown_table(PARAMETERS, RUNTIME))'")
