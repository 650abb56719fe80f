# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
feedforward_terms: each subset of the five terms against the core's separate terms and Pinocchio.

The reference of a mode is the sum of independently computed pieces: M(q)a from mass_matrix
(armature on its diagonal), coriolis_torques, gravity_torques, J_bᵀF_tip as the rigid model's
τ(q, v, a, F) − τ(q, v, a, 0), and friction_torques at the measured or the given velocity.
"""
import itertools

from invdyn_ros import ModelParameters, RobotModel
from invdyn_ros.description.parameters import Friction, JointParameters
from invdyn_ros.errors import SettingsError, StateError
from invdyn_ros.live import feedforward
from invdyn_ros.live.settings import DEFAULTS, validate
from invdyn_ros.live.terms import feedforward_torques, TERMS, terms_problem
import numpy as np
from pin_oracle import assert_close, PinOracle, random_states, urdf_text
import pytest

ARM = urdf_text('arm7')
TIP = 'tool0'
PARAMS = ModelParameters(robot='arm7', joints={
    f'joint{i}': JointParameters(
        friction=Friction(coulomb=0.3 + 0.1 * i, viscous=0.05 * i, offset=0.02 * (i - 4),
                          velocity_scale=0.05),
        armature=0.1 * i) for i in range(1, 8)}, source='test params')
PAYLOAD = (1.2, (0.01, -0.02, 0.05), (0.002, 0.0, 0.0, 0.003, 0.0, 0.001))
MODES = [list(c) for r in range(1, 6) for c in itertools.combinations(TERMS, r)]


def config(terms=TERMS, payload=None, **values):
    """Return a loaded configuration for arm7 (tip tool0) with ``terms`` and the PARAMS."""
    settings = validate({**DEFAULTS, 'robot_description': ARM, 'tip_link': TIP,
                         'feedforward_terms': list(terms), **values})
    base = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    if payload is not None:
        settings = validate({**DEFAULTS, 'robot_description': ARM, 'tip_link': TIP,
                             'feedforward_terms': list(terms), 'payload.mass': payload[0],
                             'payload.com': list(payload[1]),
                             'payload.inertia': list(payload[2]), **values})
    cfg = feedforward.load(settings, base)
    assert not isinstance(cfg, str), cfg
    return cfg


def with_params(cfg):
    """Return ``cfg`` with its model replaced by the one with PARAMS (as a file would)."""
    base = cfg.base_model.with_parameters(PARAMS)
    settings = cfg.settings
    cfg = feedforward.load(settings, base)
    assert not isinstance(cfg, str), cfg
    return cfg


def pieces(model, q, v, a, w, vf):
    """Return {term: its torque} computed one by one by the core."""
    rigid = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    if model.payload is not None:
        mass, com, I_com = model.payload
        rigid = rigid.with_payload(mass, com, I_com[np.triu_indices(3)])
    return {'inertial': model.mass_matrix(q) @ a,
            'coriolis': model.coriolis_torques(q, v),
            'gravity': model.gravity_torques(q),
            'tip_wrench': rigid.inverse_dynamics(q, v, a, w) - rigid.inverse_dynamics(q, v, a),
            'friction': model.friction_torques(v if vf is None else vf)}


@pytest.fixture(scope='module')
def states():
    """Return three random (q, v, a) of arm7 and a wrench."""
    rng = np.random.default_rng(10)
    base = RobotModel.from_urdf_string(ARM, tip_link=TIP)
    out = [random_states(rng, ARM, base.joint_names) for _ in range(3)]
    return out, rng.normal(size=6) * np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])


@pytest.mark.parametrize('terms', MODES, ids=['+'.join(m) for m in MODES])
@pytest.mark.parametrize('desired', [False, True], ids=['measured', 'desired'])
def test_each_mode_is_the_sum_of_its_terms(states, terms, desired):
    cfg = with_params(config(terms, payload=PAYLOAD))
    model = cfg.model
    assert model.parameters is PARAMS and model.payload is not None
    rng = np.random.default_rng(len(terms))
    for q, v, a in states[0]:
        vf = rng.normal(size=v.shape) if desired else None
        ref = pieces(model, q, v, a, states[1], vf)
        tau = feedforward_torques(cfg, q, v, a, states[1], vf)
        expect = sum(ref[t] for t in terms)
        assert_close(tau, expect, 1e-10, '+'.join(terms))
        if set(terms) == set(TERMS):
            fv = vf if vf is not None else v
            np.testing.assert_array_equal(
                tau, model.inverse_dynamics(q, v, a, states[1], friction_velocity=fv))


def test_named_modes_against_the_core(states):
    (q, v, a), _ = states[0][0], states[1]
    cfg = with_params(config(['gravity']))
    np.testing.assert_allclose(feedforward_torques(cfg, q, v, a, None),
                               cfg.model.gravity_torques(q), rtol=0, atol=1e-12)
    cfg = with_params(config(['gravity', 'friction']))
    np.testing.assert_allclose(feedforward_torques(cfg, q, v, a, None),
                               cfg.model.gravity_torques(q) + cfg.model.friction_torques(v),
                               rtol=0, atol=1e-12)
    # 'desired': friction at the given velocity, not at the measured one.
    vd = v + 0.3
    np.testing.assert_allclose(feedforward_torques(cfg, q, v, a, None, vd),
                               cfg.model.gravity_torques(q) + cfg.model.friction_torques(vd),
                               rtol=0, atol=1e-12)
    assert not np.allclose(cfg.model.friction_torques(vd), cfg.model.friction_torques(v))


def test_modes_against_pinocchio(states):
    pin = pytest.importorskip('pinocchio')
    if int(pin.__version__.split('.')[0]) < 3:
        pytest.skip('Pinocchio 2.x rnea ignores model.armature')
    cfg = with_params(config(['inertial', 'coriolis', 'gravity']))
    oracle = PinOracle(ARM, cfg.model.joint_names)
    oracle.set_armature(cfg.model.armature)
    zero = np.zeros(cfg.model.nq)
    for q, v, a in states[0]:
        assert_close(feedforward_torques(cfg, q, v, a, None), oracle.inverse_dynamics(q, v, a),
                     1e-9, 'rigid terms with armature vs pin')
    inertial = with_params(config(['inertial']))
    for q, v, a in states[0]:
        # M a alone: Pinocchio's τ(q, 0, a) without gravity is τ(q, 0, a) − g(q).
        ref = oracle.inverse_dynamics(q, zero, a) - oracle.gravity_torques(q)
        assert_close(feedforward_torques(inertial, q, v, a, None), ref, 1e-9, 'M a vs pin')


def test_default_mode_without_parameters_is_inverse_dynamics(states):
    cfg = config()
    assert cfg.terms.full and cfg.terms.twin is None
    q, v, a = states[0][1]
    np.testing.assert_array_equal(feedforward_torques(cfg, q, v, a, states[1]),
                                  cfg.model.inverse_dynamics(q, v, a, states[1]))


def test_unused_velocity_is_still_checked(states):
    q, v, a = states[0][0]
    cfg = with_params(config(['gravity']))
    bad = v.copy()
    bad[2] = np.nan
    with pytest.raises(StateError):
        feedforward_torques(cfg, q, bad, a, None)
    bad_q = q.copy()
    bad_q[0] = np.inf
    with pytest.raises(StateError):
        feedforward_torques(cfg, bad_q, v, a, None)


@pytest.mark.parametrize('value, reason', [
    (['gravity', 'gravty'], "unknown term 'gravty'"),
    (['gravity', 'gravity'], 'gravity listed more than once'),
    ([], 'at least one term'),
    ([''], "unknown term ''"),
    ('gravity', 'must be a list'),
])
def test_bad_terms_are_refused(value, reason):
    assert reason in terms_problem(value)
    with pytest.raises(SettingsError) as err:
        validate({**DEFAULTS, 'feedforward_terms': value})
    assert err.value.parameter == 'feedforward_terms'
    assert str(err.value).startswith('feedforward_terms: ') and reason in str(err.value)


def test_friction_velocity_values():
    assert validate({**DEFAULTS, 'friction_velocity': 'desired'}).friction_velocity == 'desired'
    with pytest.raises(SettingsError, match="friction_velocity .*'commanded'"):
        validate({**DEFAULTS, 'friction_velocity': 'commanded'})
    assert validate(DEFAULTS).feedforward_terms == TERMS
