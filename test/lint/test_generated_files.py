# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""config/invdyn.yaml and the manual's parameter tables are the ones the declarations generate."""
from pathlib import Path

from invdyn_ros.cli.generate_docs import main, stale
from invdyn_ros.live.settings import DEFAULTS, PARAMETERS
import yaml

ROOT = Path(__file__).resolve().parents[2]


def test_no_generated_file_is_stale():
    assert stale(ROOT) == [], 'run python -m invdyn_ros.cli.generate_docs (make generate)'
    assert main(['--check']) == 0


def test_the_parameter_file_holds_every_default_the_declaration_gives():
    text = (ROOT / 'config' / 'invdyn.yaml').read_text(encoding='utf-8')
    params = yaml.safe_load(text)['/**/inverse_dynamics']['ros__parameters']
    flat = {}
    for key, value in params.items():
        if isinstance(value, dict):
            flat.update({f'{key}.{k}': v for k, v in value.items()})
        else:
            flat[key] = value
    unset = {name for name, spec in PARAMETERS.items() if spec.default is None}
    # robot_description is left to the launch file (its urdf argument) or the topic.
    assert set(flat) == set(PARAMETERS) - unset - {'robot_description'}
    for name, value in flat.items():
        assert value == DEFAULTS[name] and type(value) is type(DEFAULTS[name]), name
    for name in PARAMETERS:
        assert name.split('.')[-1] in text, name
