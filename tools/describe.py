# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Write bags/README.md from the bags themselves: robot, duration, rates, topics, how made.

Run by tools/make_bags.py after recording, or alone: `python -m tools.make_bags --readme-only`.
"""
from pathlib import Path

from invdyn_ros import RobotModel
from invdyn_ros.bag.bagio import BagReader
from invdyn_ros.bag.check import judge
import numpy as np

BAGS = Path(__file__).resolve().parents[1] / 'bags'

INTRO = """# Bundled bags

rosbag2 bags (MCAP storage, zstd-compressed chunks, metadata version 9), each recorded from a
live run of `invdyn_node` by `tools/make_bags.py` (`make bags` regenerates all of them and this
file). Per bag a driver (`tools/driver.py`, rclpy) published the node's inputs and an
independent reference, `invdyn_node` ran as its own process, and `invdyn_record` wrote
everything it saw:

- `/robot_description` (std_msgs/String, transient local): the bundled URDF named below;
- `/joint_states` (sensor_msgs/JointState: position, velocity): a smooth excitation, per joint a
  sum of three sines (about 0.2, 0.5 and 1 Hz) centred in the joint limits, under a quintic 1 s
  fade-in and fade-out (the robot starts and ends at rest); header stamps are wall-clock times
  on the sample grid plus a uniform jitter of +-15 % of the period (a sensor's uneven stamps),
  and the motion is evaluated at the stamp;
- `/desired_accelerations` (trajectory_msgs/JointTrajectory, one point, `accelerations`): the
  analytic second derivative at the same stamp, sent right after the previous joint state, a
  period before its own (invdyn_node holds the latest one it received);
- `/tip_wrench` (geometry_msgs/WrenchStamped, `frame_id` = tip link, only with a tip link):
  with every 5th sample, sent with its acceleration; a slow swing of all six components plus
  a 15 N contact push (force -z) from 40 % to 75 % of the run; each joint state uses the
  latest wrench;
- `/reference_torques` (sensor_msgs/JointState, effort): Pinocchio's inverse dynamics at the
  same states (`test/support/pin_oracle.py`; mimic joints by projection, tip wrench by J^T F);
- `/feedforward_torques` (sensor_msgs/JointState, effort): what `invdyn_node` answered.

invdyn_node pairs each joint state with the latest acceleration and tip wrench it has received.
When it falls behind (2 cores shared with the driver and the recorder), rclpy hands it a
waiting joint state before a waiting acceleration, and two topics may arrive out of order, so
some answers are computed with a neighbouring sample's acceleration or wrench.
`invdyn_ros/bag/check/explain.py` sorts the recorded answers into right, mispaired (exactly the
dynamics of the state with another sample's acceleration or wrench) and wrong; the counts are
below, and no answer is wrong. `invdyn_check --reference-topic /feedforward_torques` therefore
shows errors on the mispaired samples, while the offline check against `/reference_torques`
agrees to round-off.

Log times are the recorder's receive times. Check a bag with
`invdyn_check bags/NAME --reference-topic /reference_torques` (or `/feedforward_torques`), replay
it with `invdyn_play bags/NAME`.
"""


def _rate(stamps: np.ndarray) -> str:
    if stamps.size < 2:
        return '-'
    dt = np.diff(np.sort(stamps)) * 1e-9
    return f'{1.0 / np.median(dt):.0f} Hz'


def describe(path: Path, tip_link=None) -> str:
    """Return the markdown section of one bag."""
    with BagReader(path) as reader:
        topics = dict(reader.topics)
        stamps = {t: [] for t in topics}
        xml = None
        for topic, stamp, raw in reader.messages():
            stamps[topic].append(stamp)
            if topic == '/robot_description':
                xml = reader.deserialize(raw, topic).data
    model = RobotModel.from_urdf_string(xml, tip_link=tip_link)
    size = sum(f.stat().st_size for f in path.iterdir()) / 1e6
    js = np.array(stamps['/joint_states'])
    verdict = judge(path)
    lines = [
        f'## `{path.name}`', '',
        f'- robot: {model.summary()}; URDF `urdf/{model.robot_name}.urdf`'
        + (f', tip link `{tip_link}`' if tip_link else ', no tip link (no tip wrench)'),
        f'- duration: {(js.max() - js.min()) * 1e-9:.2f} s of joint states; size {size:.2f} MB',
        f'- invdyn_node answers, judged against the inputs in the bag: {verdict.line()}',
        '', '| topic | type | messages | rate (median receive interval) |',
        '| --- | --- | --- | --- |']
    for name, meta in topics.items():
        lines.append(f'| `{name}` | {meta.msgtype} | {meta.count} | '
                     f'{_rate(np.array(stamps[name]))} |')
    return '\n'.join(lines) + '\n'


def write_readme(specs, out_dir: Path = BAGS) -> str:
    """Write out_dir/README.md for the bags of `specs` that exist; return the text."""
    parts = [INTRO]
    for spec in specs:
        path = out_dir / spec.name
        if (path / 'metadata.yaml').is_file():
            parts.append(describe(path, spec.tip_link)
                         + f'- made by: `python -m tools.make_bags {spec.name}` — joint states at '
                         f'{spec.rate:g} Hz for {spec.duration:g} s, excitation amplitude '
                         f'{spec.amplitude:g} of the joint ranges, seed {spec.seed}\n')
    text = '\n'.join(parts)
    (out_dir / 'README.md').write_text(text)
    return text
