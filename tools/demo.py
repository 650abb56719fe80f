# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
`make demo`: the whole loop on the bundled 7-DoF arm, in well under a minute.

1. start invdyn_node (tip link tool0) on a loopback-only DDS domain;
2. give it the robot description from bags/arm7_excitation and wait for its first answer;
3. record its inputs and answers with invdyn_record while invdyn_play replays the bag's inputs
   (joint states at 500 Hz, desired accelerations, tip wrench) and Pinocchio's reference torques;
4. stop everything, then run invdyn_check on the recording (the offline, batched computation
   against Pinocchio), judge the live answers against the recorded inputs, and compare them
   with the answers recorded in the bag when it was made.
Outputs go to out/demo/ (recording/, check.png, processes.log). Exit status 0 when it all worked:
every joint state answered, none wrong, at most MAX_MISPAIRED of them mispaired.
"""
from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys
import time

from invdyn_ros.live.procs import console, stop
from probe import first_joint_state, Probe

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'arm7_excitation'
OUT = ROOT / 'out' / 'demo'
INPUTS = ['/robot_description', '/joint_states', '/desired_accelerations', '/tip_wrench',
          '/reference_torques']
NODE_INPUTS = ['/robot_description', '/joint_states', '/desired_accelerations', '/tip_wrench']
"""The played topics invdyn_node subscribes to (the recorder subscribes to all of them)."""
RECORDED = INPUTS + ['/feedforward_torques']
MAX_MISPAIRED = 0.001
"""The share of joint states the live judge may find mispaired before the demo fails."""


def say(text: str) -> None:
    """Print a demo step."""
    print(f'[demo] {text}', flush=True)


def main() -> int:
    """Run the demo; return the exit status."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', '61')
    os.environ['PYTHONUNBUFFERED'] = '1'
    if not BAG.is_dir():
        say(f'{BAG} is missing: run `make bags` first')
        return 1
    shutil.rmtree(OUT, ignore_errors=True)
    OUT.mkdir(parents=True)
    recording, plot = OUT / 'recording', OUT / 'check.png'
    log = (OUT / 'processes.log').open('w')
    node = recorder = None
    started = time.monotonic()
    try:
        say(f'1/5 starting invdyn_node (arm7, tip link tool0) on ROS_DOMAIN_ID='
            f'{os.environ["ROS_DOMAIN_ID"]}, loopback only')
        node = subprocess.Popen(console('invdyn_node') + ['--ros-args', '-p', 'tip_link:=tool0'],
                                stdout=log, stderr=subprocess.STDOUT)
        say('2/5 giving it the robot description from the bag; waiting for its first answer')
        subprocess.run(console('invdyn_play') + [str(BAG), '--topics', '/robot_description',
                                                 '--wait-for-subscribers', '30', '--quiet'],
                       check=True, stdout=log, stderr=subprocess.STDOUT)
        with Probe() as probe:
            if not probe.wait_for_answer(first_joint_state(BAG), 60.0):
                say('invdyn_node did not answer within 60 s (see out/demo/processes.log)')
                return 1
            say(f'3/5 recording {" ".join(RECORDED)} while playing {BAG.name} into the node')
            record = ['-o', str(recording), *RECORDED, '--quiet']
            recorder = subprocess.Popen(console('invdyn_record') + record, stdout=log,
                                        stderr=subprocess.STDOUT)
            # The recorder subscribes once the topics exist: the node's answers already do.
            if not probe.wait_for_subscribers({'/feedforward_torques': 1}, 30.0):
                say('invdyn_record did not subscribe within 30 s')
                return 1
        # The node and the recorder listen; the graph may list one of them late.
        both = [f'{topic}=2' for topic in NODE_INPUTS]
        subprocess.run(console('invdyn_play') + [str(BAG), '--topics', *INPUTS,
                                                 '--wait-for-subscribers', '30',
                                                 '--min-subscribers', *both], check=True)
        time.sleep(1.0)
        say('4/5 stopping recorder and node')
        stop(recorder, 'invdyn_record')
        stop(node, 'invdyn_node')
        say(f'5/5 invdyn_check {recording.relative_to(ROOT)} --reference-topic '
            '/reference_torques --plot ...')
        return _report(recording, plot, started)
    finally:
        stop(recorder, 'invdyn_record')
        stop(node, 'invdyn_node')
        log.close()


def _report(recording: Path, plot: Path, started: float) -> int:
    from invdyn_ros.bag.check import compare, efforts, judge
    from invdyn_ros.cli.check import main as check_main
    import numpy as np

    # Paths as the user would type them from the clone (make demo runs there).
    rc = check_main([os.path.relpath(recording), '--reference-topic', '/reference_torques',
                     '--plot', os.path.relpath(plot)])
    if rc != 0:
        return rc
    verdict = judge(recording)
    print(f'live invdyn_node, judged against the inputs it got: {verdict.line()}')
    earlier = judge(BAG)
    both = np.intersect1d(verdict.right_stamps, earlier.right_stamps)
    live = efforts(recording, '/feedforward_torques')
    then = efforts(BAG, '/feedforward_torques', live.joint_names)
    same = compare(_only(live, both), _only(then, both))
    print(f'regression, on the {both.size} states answered right now and when the bag was '
          f'made: max |difference| {float(same.max_abs.max()):.3e} N m')
    say(f'plot: {plot.relative_to(ROOT)}; recording: {recording.relative_to(ROOT)}; '
        f'{time.monotonic() - started:.0f} s in all')
    return 0 if _passed(verdict) else 1


def _passed(verdict) -> bool:
    """Say whether the live judge's verdict is a pass; print why not."""
    failures = verdict.failures(MAX_MISPAIRED)
    for failure in failures:
        say(f'FAILED: {failure}')
    return not failures


def _only(series, stamps):
    from invdyn_ros.bag.check import EffortSeries
    import numpy as np
    keep = np.isin(series.stamp_ns, stamps)
    return EffortSeries(series.stamp_ns[keep], series.joint_names, series.effort[keep])


if __name__ == '__main__':
    sys.exit(main())
