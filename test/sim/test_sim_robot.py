# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The simulated robot against the core: MuJoCo's own dynamics as an independent oracle.

MuJoCo parses the URDF itself and integrates its own equations; the core's RNEA, CRBA and
forward dynamics must agree with ``mj_inverse`` and ``mj_forward`` to rounding (1e-9 relative,
measured ~1e-14) on the bundled robots, with the joint terms (armature, viscous and Coulomb
friction) and a payload the URDF does not have.
"""
from pathlib import Path

from invdyn_ros.core.model import RobotModel
from invdyn_ros.description.parameters import Friction, JointParameters, ModelParameters
from invdyn_ros.errors import SimulationError
from invdyn_ros.sim.control import gains_problem, per_joint, Tracker, TrackingError
from invdyn_ros.sim.settings import DEFAULTS, validate
import numpy as np
import pytest

pytest.importorskip('mujoco', reason='MuJoCo is not installed (pip install invdyn_ros[sim])')
from invdyn_ros.sim.robot import SimRobot  # noqa: E402, I100 - after the skip above

URDF = Path(__file__).resolve().parents[2] / 'urdf'
TOL = 1e-9
Q_ARM = np.array([0.0, 0.5, 0.0, -1.5, 0.0, 1.5, 0.0])


@pytest.fixture(autouse=True)
def _own_directory(tmp_path, monkeypatch):
    """Run in a directory of the test's own: MuJoCo logs its warnings to ./MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)


def _close(a, b):
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(np.asarray(a) - b)) <= TOL * scale, (a, b)


def _states(n, seed, count=5):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-2.0, 2.0, (3, n)) for _ in range(count)]


@pytest.mark.parametrize('robot', ['arm7', 'iiwa7', 'ur6'])
def test_inverse_and_forward_dynamics_match_mujoco(robot):
    xml = (URDF / f'{robot}.urdf').read_text()
    model = RobotModel.from_urdf_string(xml)
    sim = SimRobot(xml, joints=model.joint_names)
    for q, v, a in _states(model.nq, 1):
        tau = model.inverse_dynamics(q, v, a)
        _close(sim.inverse(q, v, a), tau)
        _close(sim.accelerations(q, v, tau), a)
        sim.set_state(q, v)
        _close(sim.mass_matrix(), model.mass_matrix(q))


def _true_parameters(model):
    joints = {name: JointParameters(Friction(coulomb=0.5 + 0.1 * k, viscous=0.2 + 0.05 * k,
                                             offset=0.01 * k, velocity_scale=0.02),
                                    armature=0.05 * (k + 1))
              for k, name in enumerate(model.joint_names)}
    return ModelParameters(robot=model.robot_name, joints=joints, source='test')


def test_joint_terms_and_payload_match_the_core_model():
    xml = (URDF / 'arm7.urdf').read_text()
    model = RobotModel.from_urdf_string(xml, tip_link='tool0')
    params = _true_parameters(model)
    mass, com, inertia = 1.3, (0.01, -0.02, 0.07), (0.006, 0.0005, -0.0002, 0.005, 0.0003, 0.004)
    sim = SimRobot(xml, joints=model.joint_names, params=params,
                   payload=('tool0', mass, com, inertia))
    expected = model.with_parameters(params).with_payload(mass, com, inertia)
    for q, v, a in _states(model.nq, 2):
        tau = expected.inverse_dynamics(q, v, a)
        _close(sim.inverse(q, v, a), tau)
        _close(sim.accelerations(q, v, tau), a)


def test_link_inertials_of_a_parameters_file_replace_the_urdf_ones():
    from invdyn_ros.description.parameters import LinkInertial
    xml = (URDF / 'arm7.urdf').read_text()
    model = RobotModel.from_urdf_string(xml)
    link = LinkInertial(mass=2.5, com=(0.0, 0.05, -0.02),
                        inertia=(0.02, 0.0, 0.001, 0.03, 0.0, 0.015))
    params = ModelParameters(robot=model.robot_name, links={'link4': link}, source='test')
    sim = SimRobot(xml, joints=model.joint_names, params=params)
    for q, v, a in _states(model.nq, 3):
        _close(sim.inverse(q, v, a), model.with_parameters(params).inverse_dynamics(q, v, a))
        # ...and the change is not nothing: the URDF's own link4 gives other torques.
        assert np.max(np.abs(sim.inverse(q, v, a) - model.inverse_dynamics(q, v, a))) > 1e-3


def test_a_step_follows_the_forward_dynamics():
    xml = (URDF / 'arm7.urdf').read_text()
    model = RobotModel.from_urdf_string(xml)
    sim = SimRobot(xml, dt=0.001, joints=model.joint_names)
    q, v, _ = _states(model.nq, 4, 1)[0]
    tau = np.linspace(-3.0, 3.0, model.nq)
    sim.set_state(q, v)
    a = model.forward_dynamics(q, v, tau)
    sim.step(tau)
    q1, v1 = sim.state()
    _close(v1, v + 0.001 * a)           # semi-implicit Euler: v first, then q with the new v
    _close(q1, q + 0.001 * v1)


@pytest.mark.parametrize('robot,joint', [('dual_arm', 'left_finger_b_joint'),
                                         ('hand', 'f1_middle_joint')])
def test_mimic_joints_are_refused_naming_the_joint(robot, joint):
    with pytest.raises(SimulationError, match=f"'{joint}' has <mimic>"):
        SimRobot((URDF / f'{robot}.urdf').read_text())


def test_joints_must_name_every_movable_joint_once():
    xml = (URDF / 'arm7.urdf').read_text()
    with pytest.raises(SimulationError, match="'joint7' is missing"):
        SimRobot(xml, joints=[f'joint{k}' for k in range(1, 7)])
    with pytest.raises(SimulationError, match="'elbow' is not a movable URDF joint"):
        SimRobot(xml, joints=['elbow'] + [f'joint{k}' for k in range(2, 8)])


def test_a_parameters_file_naming_an_unknown_joint_is_refused():
    xml = (URDF / 'arm7.urdf').read_text()
    params = ModelParameters(robot='arm7', joints={'wrist': JointParameters()}, source='f.yaml')
    with pytest.raises(SimulationError, match="f.yaml: joint 'wrist'"):
        SimRobot(xml, params=params)


def test_a_diverging_simulation_raises_naming_a_joint():
    xml = (URDF / 'arm7.urdf').read_text()
    sim = SimRobot(xml)
    with pytest.raises(SimulationError, match='diverged'):
        for _ in range(100):
            sim.step(np.full(sim.nq, 1e30))


def test_position_gains_too_high_for_the_rate_are_refused_naming_a_joint():
    xml = (URDF / 'arm7.urdf').read_text()
    sim = SimRobot(xml)
    sim.set_state(Q_ARM)
    mass, n = sim.mass_matrix(), sim.nq
    problem = gains_problem(np.full(n, 2e4), mass, 0.001, sim.joint_names)
    assert problem and 'pd.kp' in problem and "joint '" in problem
    from invdyn_ros.sim.loop import pd_gains
    assert gains_problem(np.array(pd_gains(xml, Q_ARM)['pd.kp']), mass, 0.001,
                         sim.joint_names) is None
    # Refused with margin (2e4: dt^2 λ_max = 2.7, where semi-implicit Euler's bound is 4);
    # past the bound the arm does diverge: the check is not idle.
    assert gains_problem(np.full(n, 1e5), mass, 0.001, sim.joint_names)
    with pytest.raises(SimulationError, match='diverged'):
        for _ in range(500):
            q, _v = sim.state()
            sim.step(1e5 * (Q_ARM - q))


def _hold(sim, kd, implicit, steps=300):
    """Hold Q_ARM with kp 100 and ``kd``, its −kd·v explicit or by set_velocity_gain."""
    sim.set_state(Q_ARM)
    sim.set_velocity_gain(np.full(sim.nq, kd if implicit else 0.0))
    for _ in range(steps):
        q, v = sim.state()
        sim.step(100.0 * (Q_ARM - q) - (0.0 if implicit else kd) * v)


def test_an_implicit_velocity_gain_is_stable_where_an_explicit_one_diverges():
    sim = SimRobot((URDF / 'arm7.urdf').read_text())
    with pytest.raises(SimulationError, match='diverged'):
        _hold(sim, 20.0, implicit=False)
    _hold(sim, 20.0, implicit=True)
    assert np.all(np.isfinite(sim.state()[1]))
    # The applied torque a step reports includes the gain's −kd·v at the end of the step.
    q, v = sim.state()
    applied = sim.step(np.zeros(sim.nq))
    assert applied == pytest.approx(-20.0 * sim.state()[1])


def test_tracker_holds_the_start_then_follows_a_trajectory():
    tracker = Tracker(('a', 'b'), np.array([0.1, 0.2]))
    q, v = tracker.desired(5)
    assert q.tolist() == [0.1, 0.2] and v.tolist() == [0.0, 0.0]
    assert tracker.accept(10**9, ['b'], [0.0, 1.0], np.array([[0.2], [1.2]]), None, None,
                          now_ns=0) is None
    q, v = tracker.desired(int(1.5e9))
    assert q == pytest.approx([0.1, 0.7]) and v == pytest.approx([0.0, 1.0])
    assert tracker.active(int(1.5e9)) and not tracker.active(int(2.5e9))
    assert 'not a simulated joint' in tracker.accept(0, ['c'], [0.0], np.zeros((1, 1)), None,
                                                     None, now_ns=0)
    assert 'no positions' in tracker.accept(0, ['a'], [0.0], None, np.zeros((1, 1)), None,
                                            now_ns=0)


def test_tracking_error_statistics():
    err = TrackingError(2, every=2)
    for k, e in enumerate(([1.0, -2.0], [3.0, 0.0], [-1.0, 2.0])):
        err.add(k * 10**9, np.array(e))
    assert err.rms() == pytest.approx(np.sqrt([11 / 3, 8 / 3]))
    assert err.peak.tolist() == [3.0, 2.0]
    assert [row[0] for row in err.series] == [0.0, 2.0]


def test_settings_name_the_parameter_at_fault():
    assert validate({}).clock == 'real_time'
    for values, culprit in (({'clock': 'fast'}, 'clock'), ({'rate': 5.0}, 'rate'),
                            ({'pd.kp': [float('nan')]}, 'pd.kp'), ({'pd.kd': []}, 'pd.kd'),
                            ({'feedforward_topic': 'a b'}, 'feedforward_topic'),
                            ({'payload.link': 'tool0', 'payload.com': [0.0]}, 'payload.com'),
                            ({'joints': ['a', 'a']}, 'joints')):
        with pytest.raises(SimulationError, match=culprit.replace('.', r'\.')):
            validate({**DEFAULTS, **values})
    with pytest.raises(SimulationError, match='pd.kp has 2 values'):
        per_joint([1.0, 2.0], 3, 'pd.kp')
