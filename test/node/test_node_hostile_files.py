# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node refuses hostile model_parameters_file values without reading, hanging or leaking.

The node runs as its own process (the console script). A peer streams joint states at 500 Hz
while another participant sets ``model_parameters_file`` through the parameter service to
/dev/zero, a FIFO, a 100 MB file, a file of /etc/shadow's shape, a /proc file and a symbolic
link to each. Every set must fail at once with a reason that quotes nothing of the file; the
node keeps answering (the share of states answered is printed and checked), its resident
memory stays within 10 MB of before, and a real parameters file is still applied after all.
"""
import os
from pathlib import Path
import threading
import time

from invdyn_ros import RobotModel
from invdyn_ros.description.safe_file import MAX_BYTES
from node_harness import ARM, NAMES, Q
import numpy as np
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from test_node_process import params_file, Peer, start, stop

SECRET = 'root:$6$s3cr3tHash$abc:20228:0:99999:7:::\nbackup:*:20228:0:99999:7:::\n'
RATE = 500.0


def rss_kb(pid: int) -> int:
    """Return the resident set size [kB] of process ``pid``."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise AssertionError(f'no VmRSS for {pid}')


def hostile_files(tmp: Path) -> dict:
    """Return {what: path} of the files an attacker names, and a symbolic link to each."""
    fifo, big, shadow = tmp / 'fifo', tmp / 'big.yaml', tmp / 'shadow'
    os.mkfifo(fifo)
    with open(big, 'wb') as f:
        f.truncate(100 * 1_000_000)
    shadow.write_text(SECRET)
    files = {'/dev/zero': Path('/dev/zero'), 'FIFO': fifo, '100 MB file': big,
             'shadow-like file': shadow, '/proc file': Path('/proc/self/environ')}
    for what, target in list(files.items()):
        link = tmp / f'link_{len(files)}'
        link.symlink_to(target)
        files[f'symlink to {what}'] = link
    return files


class Stream:
    """Publish joint states at RATE with growing stamps from a thread; count what is answered."""

    def __init__(self, peer: Peer) -> None:
        self.peer, self.sent, self.stop = peer, [], threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        period, k = 1.0 / RATE, 0
        start = time.monotonic()
        while not self.stop.is_set():
            k += 1
            msg = JointState(name=NAMES, position=Q)
            msg.header.stamp.sec, msg.header.stamp.nanosec = 2000 + k // 1000, (k % 1000) * 1000
            self.sent.append((msg.header.stamp.sec, msg.header.stamp.nanosec))
            self.peer.pub.publish(msg)
            self.stop.wait(max(0.0, start + k * period - time.monotonic()))

    def answered(self) -> float:
        """Stop streaming; return the share of the states sent that got an answer."""
        self.stop.set()
        self.thread.join(timeout=5.0)
        time.sleep(1.0)
        got = {(a.header.stamp.sec, a.header.stamp.nanosec) for a in self.peer.answers}
        return len(got & set(self.sent)) / max(1, len(self.sent))


def set_file(peer: Peer, namespace: str, path: str):
    """Set model_parameters_file through the service; return (result, seconds it took)."""
    client = peer.node.create_client(SetParameters, f'{namespace}/inverse_dynamics/set_parameters')
    try:
        assert client.wait_for_service(timeout_sec=20.0), 'no set_parameters service'
        request = SetParameters.Request(parameters=[ParameterMsg(
            name='model_parameters_file',
            value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=path))])
        started = time.monotonic()
        future = client.call_async(request)
        deadline = started + 20.0
        while not future.done():
            assert time.monotonic() < deadline, f'no answer to setting {path}'
            time.sleep(0.01)
        return future.result().results[0], time.monotonic() - started
    finally:
        peer.node.destroy_client(client)


def test_hostile_parameter_files_are_refused_while_the_node_answers(ros_context, tmp_path):
    ns = f'/hostile{os.getpid()}'
    good = tmp_path / 'good.yaml'
    good.write_text('invdyn_model_parameters: 1\nrobot: arm7\njoints:\n'
                    '  joint2: {friction: {offset: 1.5}}\n')
    proc = start(ns, params_file(tmp_path / 'p.yaml', robot_description=ARM))
    peer = Peer(ros_context, ns)
    try:
        peer.first_answer(proc)
        time.sleep(2.0)   # start-up over: the memory baseline is the running node's
        before = rss_kb(proc.pid)
        stream = Stream(peer)
        for what, path in hostile_files(tmp_path).items():
            result, took = set_file(peer, ns, str(path))
            assert not result.successful, f'{what}: accepted'
            said = result.reason.replace(str(path), '')
            assert 'refused' in said, f'{what}: {result.reason}'
            for secret in ('s3cr3t', 'root:', 'backup', '20228'):
                assert secret not in said, f'{what}: the refusal quotes the file: {said}'
            assert took < 5.0, f'{what}: the set took {took:.1f} s'
        share = stream.answered()
        after = rss_kb(proc.pid)
        print(f'hostile files: {share:.2%} of {len(stream.sent)} joint states answered at '
              f'{RATE:g} Hz during the sets; RSS {before / 1024:.1f} -> {after / 1024:.1f} MB '
              f'(cap {MAX_BYTES} bytes)')
        assert share >= 0.999, f'only {share:.2%} of the joint states answered'
        assert after - before <= 10 * 1024, f'RSS grew {(after - before) / 1024:.1f} MB'
        result, _ = set_file(peer, ns, str(good))
        assert result.successful, result.reason
        expected = RobotModel.from_urdf_string(ARM).inverse_dynamics(Q, [0.0] * 7, [0.0] * 7)
        expected[1] += 1.5   # the file's friction offset on joint2
        deadline = time.monotonic() + 20.0
        while not np.allclose(peer.answers[-1].effort, expected, atol=1e-9):
            assert time.monotonic() < deadline, 'the real parameters file was not applied'
            peer.pub.publish(JointState(name=NAMES, position=Q))
            time.sleep(0.05)
    finally:
        peer.close()
        rc, _, err = stop(proc, 2)
    assert rc == 0, err
    assert 's3cr3t' not in err and 'backup:' not in err, 'the log quotes the file'
