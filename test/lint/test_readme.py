# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The README's worked tip-wrench example runs and gives the number it states."""
from pathlib import Path

from invdyn_ros import RobotModel
import numpy as np

README = Path(__file__).resolve().parents[2] / 'README.md'


def test_worked_tip_wrench_example():
    text = README.read_text(encoding='utf-8')
    start = text.index("xml = '''<robot name=\"one\">")
    code = text[start:text.index('```', start)]
    namespace = {'RobotModel': RobotModel}
    exec(code, namespace)  # noqa: S102 - our own README
    model = namespace['model']
    tau = model.inverse_dynamics([0.0], [0.0], [0.0], tip_wrench=[0, 0, 0, 0, 10.0, 0])
    assert '# → [5.0]' in code
    np.testing.assert_allclose(tau, [5.0], rtol=1e-12)
    # Quick start is exactly the two commands.
    assert 'make demo' in text and 'make test' in text
