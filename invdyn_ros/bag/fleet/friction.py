# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Joint friction per bag for invdyn_check --trend: the model-parameters file's, or identified.

`friction_of(options)` returns the `friction` and `friction_source` keys of a bag's report:
per joint {coulomb [N m | N], viscous [N m s/rad | N s/m], offset [N m | N], velocity_scale
[rad/s | m/s]} (τ_f = coulomb tanh(v / velocity_scale) + viscous v + offset), with
- `--trend-identify`: invdyn_identify's friction fit (`identify=friction`: Coulomb, viscous and
  offset per joint, velocity_scale by its search; everything else at the URDF plus
  `--model-params`) on the bag's joint states in the check's window;
- else with `--model-params`: the file's values (the same every bag: the model being checked);
- else None.
It runs inside the bag's task (local process or Ray worker), which reads the bag itself.
"""
from __future__ import annotations

from pathlib import Path
import tempfile
from typing import Optional

from invdyn_ros.errors import BagError

IDENTIFIED = 'identified'


def _entry(friction) -> dict:
    return {k: float(getattr(friction, k))
            for k in ('coulomb', 'viscous', 'offset', 'velocity_scale')}


def friction_of(options, joint_names) -> tuple[Optional[dict], Optional[str], list]:
    """Return (friction per joint or None, its source, notes) for one bag's task."""
    if getattr(options, 'identify_friction', False):
        return _identified(options, joint_names)
    if options.model_params:
        from invdyn_ros.bag.check.checker import load_parameters
        from invdyn_ros.description.parameters import JointParameters
        params = load_parameters(options.model_params)
        return ({name: _entry(params.joints.get(name, JointParameters()).friction)
                 for name in joint_names}, options.model_params, [])
    return None, None, []


def _identified(options, joint_names) -> tuple[Optional[dict], Optional[str], list]:
    from invdyn_ros.bag.identify.fit import identify, IdentifyOptions
    with tempfile.TemporaryDirectory(prefix='invdyn_trend') as tmp:
        urdf = options.urdf or _description(options, Path(tmp) / 'robot.urdf')
        opts = IdentifyOptions(
            bags=(options.bag,), urdf=urdf, output=str(Path(tmp) / 'friction.yaml'),
            base_link=options.base_link, tip_link=options.tip_link, start=options.start,
            end=options.end, identify=('friction',), model_params=options.model_params,
            joint_states_topic=options.joint_states_topic, accel_window=options.accel_window)
        try:
            result = identify(opts)
        except BagError as err:
            reason = '; '.join(str(err).splitlines())
            return None, None, [f'friction not identified: {reason}']
    joints = result.parameters.joints
    from invdyn_ros.description.parameters import JointParameters
    notes = [f'friction identification: {w}' for w in result.warnings]
    return ({name: _entry(joints.get(name, JointParameters()).friction)
             for name in joint_names}, IDENTIFIED, notes)


def _description(options, path: Path) -> str:
    """Write the bag's last robot description to `path`; return it (BagError without one)."""
    from invdyn_ros.bag.bagio.bags import BagReader
    topic = options.robot_description_topic
    with BagReader(options.bag) as reader:
        last = None
        if topic in reader.topics:
            for _, _, raw in reader.messages([topic]):
                last = raw
        if last is None:
            raise BagError(f'bag {reader.path}: no message on {topic} and no --urdf given')
        text = reader.deserialize(last, topic).data
    path.write_text(text, encoding='utf-8')
    return str(path)
