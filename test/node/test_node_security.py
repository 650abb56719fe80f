# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Nothing in invdyn_node stands in the way of DDS-Security (SROS2), as far as this machine can tell.

The Fast DDS of the PyPI wheels has no security plugins, so the enclave itself cannot run here.
What can be checked: every endpoint the node creates — the compiled path's joint_states
subscription (made through rcl, outside any executor) included — belongs to the node's one
participant (one GUID prefix, that of the enclave's certificate under SROS2), and each is
allowed to the node by the shipped policy, config/sros2_policy.xml.
"""
import os
from pathlib import Path
import time
import xml.etree.ElementTree as ET

from node_harness import ARM, NAMES, Q
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from sensor_msgs.msg import JointState
from test_node_process import params_file, Peer, start, stop

POLICY = Path(__file__).resolve().parents[2] / 'config' / 'sros2_policy.xml'


def allowed(enclave: str) -> dict:
    """Return {'subscribe'|'publish'|'reply'|'request': set of names} of an enclave's profile."""
    root = ET.parse(POLICY).getroot()
    found = {'subscribe': set(), 'publish': set(), 'reply': set(), 'request': set()}
    for node in root.iter('enclave'):
        if node.get('path') != enclave:
            continue
        for group in node.iter():
            for kind in found:
                if group.get(kind) == 'ALLOW':
                    found[kind] |= {item.text for item in group}
    return found


def relative(name: str, namespace: str) -> str:
    """Return a graph name as the policy writes it for a node in the root namespace."""
    own = f'{namespace}/inverse_dynamics/'
    if name.startswith(own):
        return '~/' + name[len(own):]
    return name[len(namespace) + 1:] if name.startswith(namespace + '/') else name.lstrip('/')


def gid_prefix(info) -> bytes:
    """Return the 12-byte participant prefix of an endpoint's GUID."""
    return bytes(info.endpoint_gid[:12])


def test_every_endpoint_is_the_nodes_participant_and_allowed_by_the_policy(ros_context,
                                                                           tmp_path):
    ns = f'/secure{os.getpid()}'
    proc = start(ns, params_file(tmp_path / 'p.yaml', tip_link='tool0',
                                 **{'observer.enabled': True}))
    peer = Peer(ros_context, ns)
    graph = peer.node
    try:
        peer.describe(proc, ARM)
        peer.first_answer(proc)
        peer.pub.publish(JointState(name=NAMES, position=Q))
        time.sleep(1.0)   # the graph lists every endpoint
        subs = graph.get_subscriber_names_and_types_by_node('inverse_dynamics', ns)
        pubs = graph.get_publisher_names_and_types_by_node('inverse_dynamics', ns)
        srvs = graph.get_service_names_and_types_by_node('inverse_dynamics', ns)
        policy = allowed('/invdyn/inverse_dynamics')
        for kind, names in (('subscribe', subs), ('publish', pubs), ('reply', srvs)):
            extra = {relative(n, ns) for n, _ in names} - policy[kind]
            assert not extra, f'{kind} not in {POLICY.name}: {sorted(extra)}'
        assert {'joint_states', 'robot_description'} <= {relative(n, ns) for n, _ in subs}
        prefixes = set()
        for topic, _ in subs:
            prefixes |= {gid_prefix(i) for i in graph.get_subscriptions_info_by_topic(topic)
                         if i.node_name == 'inverse_dynamics' and i.node_namespace == ns}
        for topic, _ in pubs:
            prefixes |= {gid_prefix(i) for i in graph.get_publishers_info_by_topic(topic)
                         if i.node_name == 'inverse_dynamics' and i.node_namespace == ns}
        assert len(prefixes) == 1, f'the node has endpoints in {len(prefixes)} participants'
        ours = {gid_prefix(i) for i in graph.get_publishers_info_by_topic(f'{ns}/joint_states')}
        assert prefixes.isdisjoint(ours), "the node shares the test peer's participant"
        robot, operator = allowed('/invdyn/robot'), allowed('/invdyn/operator')
        assert {'joint_states', 'robot_description'} <= robot['publish']
        assert '/inverse_dynamics/set_parameters' in operator['request']
        assert not robot['request'], "only the operator enclave may call the node's services"
    finally:
        peer.close()
        rc, _, err = stop(proc, 2)
    assert rc == 0, err


def test_a_managed_nodes_endpoints_are_allowed_by_the_policy(ros_context, tmp_path):
    """managed:=true adds the lifecycle services and ~/transition_event: the policy has them."""
    ns = f'/secure_managed{os.getpid()}'
    proc = start(ns, params_file(tmp_path / 'p.yaml', robot_description=ARM, managed=True))
    peer = Peer(ros_context, ns)
    try:
        policy = allowed('/invdyn/inverse_dynamics')
        deadline = time.monotonic() + 20.0
        while True:
            try:
                srvs = peer.node.get_service_names_and_types_by_node('inverse_dynamics', ns)
            except _rclpy.NodeNameNonExistentError:   # not discovered yet
                srvs = []
            if any(n.endswith('/change_state') for n, _ in srvs):
                break
            assert proc.poll() is None and time.monotonic() < deadline, 'no lifecycle services'
            time.sleep(0.1)
        time.sleep(1.0)   # the graph lists every endpoint
        pubs = peer.node.get_publisher_names_and_types_by_node('inverse_dynamics', ns)
        srvs = peer.node.get_service_names_and_types_by_node('inverse_dynamics', ns)
        assert '~/transition_event' in {relative(n, ns) for n, _ in pubs}
        for kind, names in (('publish', pubs), ('reply', srvs)):
            extra = {relative(n, ns) for n, _ in names} - policy[kind]
            assert not extra, f'{kind} not in {POLICY.name}: {sorted(extra)}'
    finally:
        peer.close()
        rc, _, err = stop(proc, 2)
    assert rc == 0, err
