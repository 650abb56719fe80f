# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
invdyn_node over real DDS with model_parameters_file, use_urdf_dynamics and feedforward_terms.

Every answer is checked against the core (``with_parameters`` models and its separate terms):
at start, after a runtime swap of the file, for each common feedforward_terms mode; bad files
and bad term lists are refused at start and on set, the old model answering on.
"""
import threading
import time

from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.node.node import InverseDynamicsNode, StartupError
from node_harness import ARM, BUILD_TIMEOUT, Harness, NAMES, overrides, Q, trajectory
import numpy as np
import pytest

V = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6])
A = np.array([1.0, -0.5, 0.3, 2.0, -1.0, 0.4, 3.0])
TIP = 'tool0'
FILE = """invdyn_model_parameters: 1
robot: arm7
joints:
  joint2:
    friction: {coulomb: 1.5, viscous: 0.3, offset: 0.2, velocity_scale: 0.05}
    armature: 0.4
  joint7:
    friction: {coulomb: 0.25, viscous: 0.02}
    armature: 0.05
"""
OTHER = FILE.replace('coulomb: 1.5', 'coulomb: 3.0').replace('armature: 0.4', 'armature: 1.2')
DYN_ARM = ARM.replace('<limit', '<dynamics damping="0.8" friction="0.6"/><limit', 1)


def rigid() -> RobotModel:
    """Return the core's model of the node's arm (tip tool0), without parameters."""
    return RobotModel.from_urdf_string(ARM, tip_link=TIP)


def core(path) -> RobotModel:
    """Return the core's model with the parameters file at ``path``."""
    return rigid().with_parameters(ModelParameters.from_yaml(path))


@pytest.fixture
def files(tmp_path):
    """Return paths of two good parameters files for arm7."""
    good, other = tmp_path / 'arm7_params.yaml', tmp_path / 'arm7_other.yaml'
    good.write_text(FILE)
    other.write_text(OTHER)
    return str(good), str(other)


@pytest.fixture
def arm(module_context, files):
    """Yield a harness for arm7 with tip tool0 and the first parameters file."""
    # Accelerations held for a minute: parameter sets between them and the states take time.
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          model_parameters_file=files[0],
                                          acceleration_timeout=60.0))
    yield h
    h.close()


def with_acceleration(h: Harness, a) -> None:
    """Publish desired accelerations ``a`` for all joints and wait for their acceptance."""
    before = h.node.activity.counts['desired_accelerations']
    h.pub_acc.publish(trajectory(NAMES, a))
    h.wait(lambda: h.node.activity.counts['desired_accelerations'] > before,
           'the node accepting the accelerations')


def status_values(h: Harness) -> dict:
    """Return the values of the latest /diagnostics status of the harness's node."""
    name = f'{h.namespace}/inverse_dynamics: feed-forward torques'
    with h.cond:
        found = [st for d in h.diagnostics for st in d.status if st.name == name]
    return {kv.key: kv.value for kv in found[-1].values} if found else {}


def test_parameters_file_gives_the_cores_numbers(arm, files):
    model = core(files[0])
    with_acceleration(arm, A)
    tau = arm.torques(NAMES, Q, V)
    np.testing.assert_allclose(tau, model.inverse_dynamics(Q, V, A), rtol=0, atol=1e-11)
    # Not the rigid body's: the file's friction and armature are in.
    extra = model.armature * A + model.friction_torques(V)
    np.testing.assert_allclose(tau - rigid().inverse_dynamics(Q, V, A), extra, atol=1e-10)
    assert abs(extra[1]) > 1.0
    arm.wait(lambda: status_values(arm).get('model parameters file') == files[0],
             'diagnostics naming the parameters file', timeout=4.0)
    values = status_values(arm)
    assert values['feedforward terms'] == 'inertial, coriolis, gravity, tip_wrench, friction'
    assert values['friction velocity'] == 'measured'
    assert files[0] in values['model']


@pytest.mark.parametrize('flag', [False, True])
def test_use_urdf_dynamics_reads_the_tags_only_when_true(module_context, flag):
    assert DYN_ARM != ARM
    h = Harness(module_context, overrides(robot_description=DYN_ARM, use_urdf_dynamics=flag))
    try:
        model = RobotModel.from_urdf_string(DYN_ARM, urdf_dynamics=flag)
        tau = h.torques(NAMES, Q, V)
        np.testing.assert_allclose(tau, model.inverse_dynamics(Q, V, np.zeros(7)), rtol=0,
                                   atol=1e-11)
        plain = RobotModel.from_urdf_string(DYN_ARM).inverse_dynamics(Q, V, np.zeros(7))
        tau_f = 0.6 * np.tanh(V[0] / 0.01) + 0.8 * V[0]  # joint1 carries the tag
        assert tau[0] - plain[0] == pytest.approx(tau_f if flag else 0.0, abs=1e-11)
    finally:
        h.close()


def test_feedforward_terms_modes_and_refusals(arm, files):
    model = core(files[0])
    with_acceleration(arm, A)
    # Each common mode, set at runtime, against the core's combination of terms.
    modes = [
        (['gravity'], model.gravity_torques(Q)),
        (['gravity', 'friction'], model.gravity_torques(Q) + model.friction_torques(V)),
        (['inertial', 'gravity'], model.mass_matrix(Q) @ A + model.gravity_torques(Q)),
        (['inertial', 'coriolis', 'gravity', 'tip_wrench', 'friction'],
         model.inverse_dynamics(Q, V, A)),
    ]
    for terms, expected in modes:
        (result,) = arm.set_params(feedforward_terms=terms)
        assert result.successful, result.reason
        np.testing.assert_allclose(arm.torques(NAMES, Q, V), expected, rtol=1e-12, atol=1e-10,
                                   err_msg=str(terms))
    (result,) = arm.set_params(feedforward_terms=['gravity', 'friction'])
    assert result.successful
    before = arm.torques(NAMES, Q, V)
    for bad, reason in ((['gravity', 'frictoin'], "unknown term 'frictoin'"),
                        (['gravity', 'gravity'], 'more than once'),
                        ([''], "unknown term ''")):
        (result,) = arm.set_params(feedforward_terms=bad)
        assert not result.successful, bad
        assert reason in result.reason, result.reason
        assert arm.node.get_parameter('feedforward_terms').value == ['gravity', 'friction']
        np.testing.assert_array_equal(arm.torques(NAMES, Q, V), before)
    (result,) = arm.set_params(friction_velocity='sideways')
    assert not result.successful and 'friction_velocity' in result.reason
    arm.wait(lambda: status_values(arm).get('feedforward terms') == 'gravity, friction',
             'diagnostics listing the active terms', timeout=4.0)


def test_gravity_only_from_start(module_context):
    h = Harness(module_context, overrides(robot_description=ARM, feedforward_terms=['gravity'],
                                          acceleration_timeout=60.0))
    try:
        with_acceleration(h, A)
        np.testing.assert_allclose(h.torques(NAMES, Q, V),
                                   RobotModel.from_urdf_string(ARM).gravity_torques(Q),
                                   rtol=0, atol=1e-12)
    finally:
        h.close()


@pytest.mark.parametrize('params, culprit', [
    ({'feedforward_terms': ['gravity', 'inertia']}, "unknown term 'inertia'"),
    ({'friction_velocity': 'commanded'}, 'friction_velocity'),
    ({'model_parameters_file': '/no/such/params.yaml'}, '/no/such/params.yaml: cannot read'),
])
def test_bad_start_is_refused(module_context, params, culprit):
    with pytest.raises(StartupError, match=culprit):
        InverseDynamicsNode(context=module_context, parameter_overrides=overrides(
            robot_description=ARM, **params))
    # Without a model yet (waiting for the topic) the file is still read at start.
    if 'model_parameters_file' in params:
        with pytest.raises(StartupError, match=culprit):
            InverseDynamicsNode(context=module_context, parameter_overrides=overrides(**params))


@pytest.mark.parametrize('edit, culprit', [
    (lambda t: t.replace('joint7:', 'elbow:'), 'joints.elbow'),
    (lambda t: t.replace('robot: arm7', 'robot: panda'), "robot 'panda'"),
    (lambda t: t.replace('velocity_scale: 0.05', 'velocity_scale: -1.0'),
     'joints.joint2.friction.velocity_scale'),
    (lambda t: t + 'joints: [', 'not valid YAML'),
])
def test_bad_file_at_start_names_it(module_context, tmp_path, edit, culprit):
    path = tmp_path / 'bad.yaml'
    path.write_text(edit(FILE))
    with pytest.raises(StartupError, match=f'model_parameters_file: {path}: .*'):
        InverseDynamicsNode(context=module_context, parameter_overrides=overrides(
            robot_description=ARM, model_parameters_file=str(path)))
    with pytest.raises(StartupError) as err:
        InverseDynamicsNode(context=module_context, parameter_overrides=overrides(
            robot_description=ARM, model_parameters_file=str(path)))
    assert culprit in str(err.value)


def test_bad_file_at_runtime_is_refused_and_the_old_model_answers(arm, files, tmp_path):
    good = arm.torques(NAMES, Q, V)
    np.testing.assert_allclose(good, core(files[0]).inverse_dynamics(Q, V, np.zeros(7)),
                               rtol=0, atol=1e-11)
    cfg = arm.node.config
    bad = tmp_path / 'bad.yaml'
    bad.write_text(FILE.replace('joint7:', 'elbow:'))
    for path, culprit in ((str(bad), 'joints.elbow'), ('/no/such.yaml', 'cannot read')):
        (result,) = arm.set_params(model_parameters_file=path)
        assert not result.successful
        assert result.reason.startswith(f'model_parameters_file: {path}: ') and \
            culprit in result.reason, result.reason
        assert arm.node.config is cfg
        assert arm.node.get_parameter('model_parameters_file').value == files[0]
        np.testing.assert_array_equal(arm.torques(NAMES, Q, V), good)
    assert arm.node.activity.rejected['model_parameters_file/invalid'] == 2
    # The file edited on disk is read again when the parameter is set again (same path).
    with open(files[0], 'w') as f:
        f.write(OTHER)
    (result,) = arm.set_params(payload_mass=0.0)  # another parameter: the file is not re-read
    assert result.successful
    np.testing.assert_array_equal(arm.torques(NAMES, Q, V), good)
    (result,) = arm.set_params(model_parameters_file=files[0])
    assert result.successful, result.reason
    np.testing.assert_allclose(arm.torques(NAMES, Q, V),
                               core(files[1]).inverse_dynamics(Q, V, np.zeros(7)),
                               rtol=0, atol=1e-11)
    # "" = no file: the URDF's rigid body again.
    (result,) = arm.set_params(model_parameters_file='')
    assert result.successful
    np.testing.assert_allclose(arm.torques(NAMES, Q, V),
                               rigid().inverse_dynamics(Q, V, np.zeros(7)), rtol=0, atol=1e-11)
    arm.wait(lambda: status_values(arm).get('model parameters file') == 'none',
             'diagnostics saying no parameters file', timeout=4.0)


def test_runtime_swap_under_traffic(arm, files):
    # Each answer equals the old model's torque or the new one's, never a mix.
    with_acceleration(arm, A)
    old = core(files[0]).inverse_dynamics(Q, V, A)
    new = core(files[1]).inverse_dynamics(Q, V, A)
    assert not np.allclose(old, new)
    np.testing.assert_allclose(arm.torques(NAMES, Q, V), old, rtol=0, atol=1e-11)
    stamps, stop = [], threading.Event()

    def stream():
        while not stop.is_set():
            stamps.append(arm.send_state(NAMES, Q, V))
            time.sleep(0.002)
    sender = threading.Thread(target=stream)
    sender.start()
    try:
        for path in (files[1], files[0], files[1]):
            (result,) = arm.set_params(model_parameters_file=path)
            assert result.successful, result.reason
            time.sleep(0.05)
    finally:
        stop.set()
        sender.join()
    arm.wait(lambda: all(s in arm.answers for s in stamps), 'answers to every streamed state',
             BUILD_TIMEOUT)
    kinds = []
    for s in stamps:
        tau = np.array(arm.answers[s].effort)
        is_old = np.allclose(tau, old, rtol=0, atol=1e-11)
        assert is_old or np.allclose(tau, new, rtol=0, atol=1e-11), tau
        kinds.append('old' if is_old else 'new')
    assert set(kinds) == {'old', 'new'}
    assert kinds[-1] == 'new'


W = np.array([0.4, -0.3, 0.2, 5.0, -2.0, 8.0])
"""F_tip = (m [N m], f [N]) in tool0."""


def separate_terms(model: RobotModel) -> dict:
    """Return each feed-forward term of ``model`` at Q, V, A and W, from the core's calls."""
    plain = rigid()
    gravity = plain.gravity_torques(Q)
    return {'inertial': model.mass_matrix(Q) @ A,
            'coriolis': plain.inverse_dynamics(Q, V, np.zeros(7)) - gravity,
            'gravity': gravity,
            'tip_wrench': plain.inverse_dynamics(Q, np.zeros(7), np.zeros(7), W) - gravity,
            'friction': model.friction_torques(V)}


def test_every_terms_subset_is_the_sum_of_its_terms(module_context, files, hot_path):
    """
    All 31 feedforward_terms subsets, set at runtime with θ̈_d and F_tip held, on each pass.

    On the native pass the compiled callback answers them (its answered count grows), so it is
    checked against the same separate terms as the Python path.
    """
    from invdyn_ros.live.terms import TERMS
    from itertools import combinations
    from node_harness import wrench_msg
    h = Harness(module_context, overrides(robot_description=ARM, tip_link=TIP,
                                          model_parameters_file=files[0],
                                          acceleration_timeout=60.0, wrench_timeout=60.0))
    try:
        parts = separate_terms(core(files[0]))
        with_acceleration(h, A)
        before = h.node.activity.counts['tip_wrench']
        h.pub_wrench.publish(wrench_msg(W, TIP))
        h.wait(lambda: h.node.activity.counts['tip_wrench'] > before, 'the wrench accepted')
        for size in range(1, len(TERMS) + 1):
            for terms in combinations(TERMS, size):
                (result,) = h.set_params(feedforward_terms=list(terms))
                assert result.successful, result.reason
                native = h.node.native
                answered = native.counts()[1] if native is not None else 0
                expected = sum(parts[name] for name in terms)
                for _ in range(2):
                    np.testing.assert_allclose(h.torques(NAMES, Q, V), expected, rtol=1e-12,
                                               atol=1e-10, err_msg=str(terms))
                if hot_path == 'native':
                    assert native is not None and native.counts()[1] > answered, terms
    finally:
        h.close()


def test_a_flood_of_parameter_sets_is_refused_unchecked(module_context):
    """
    Beyond PARAMETER_SETS a second a set is refused unchecked; then sets are checked again.

    The flood is of sets the check refuses at once (an unknown feed-forward term), eight in
    flight at a time (the service's request queue keeps ten).
    """
    from invdyn_ros.node.params import PARAMETER_SETS
    h = Harness(module_context, overrides(robot_description=ARM))
    try:
        assert h.params.wait_for_services(timeout_sec=10.0)
        time.sleep(1.0)   # the budget full
        start = time.monotonic()
        results = []
        for k in range(0, 3 * PARAMETER_SETS, 8):
            futures = [h.params.set_parameters(overrides(feedforward_terms=[f'bogus{i}']))
                       for i in range(k, k + 8)]
            h.wait(lambda: all(f.done() for f in futures), 'eight sets answered')
            results += [f.result().results[0] for f in futures]
        spent = time.monotonic() - start
        assert not any(r.successful for r in results)
        flood = [r for r in results if 'parameter sets a second: refused unchecked' in r.reason]
        checked = [r for r in results if 'unknown term' in r.reason]
        assert len(flood) + len(checked) == len(results), {r.reason for r in results}
        # A burst of PARAMETER_SETS, and what the budget refilled meanwhile, is checked.
        assert PARAMETER_SETS <= len(checked) <= PARAMETER_SETS * (1 + spent) + 1, (
            len(checked), spent)
        assert flood, f'{len(results)} sets in {spent:.2f} s, none refused as a flood'
        assert h.node.activity.rejected.get('parameters/flood') == len(flood)
        time.sleep(1.0)
        (result,) = h.set_params(acceleration_timeout=0.25)
        assert result.successful, result.reason
        assert h.node.get_parameter('acceleration_timeout').value == 0.25
    finally:
        h.close()
