# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The rclpy-free half of invdyn_node: a loaded configuration and the name-to-index plans.

A :class:`Config` bundles validated settings with the models built from them and the buffers
the JointState callback fills, so one reference swap replaces all of it at once. Plans map the
``name`` list of an incoming message to model indices; they are cached per distinct list
because a publisher sends the same list every time. Units: q [rad | m], v [rad/s | m/s],
a [rad/s² | m/s²], τ [N m | N]; wrenches are (m [N m], f [N]).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import (
    Any, Dict, FrozenSet, NamedTuple, Optional, Sequence, Tuple, TYPE_CHECKING, TypeVar, Union,
)

from invdyn_ros.live.settings import Settings
import numpy as np

if TYPE_CHECKING:  # the model (and numba with it) loads when a configuration is built
    from invdyn_ros.core.model import RobotModel

PLAN_CACHE_SIZE = 32
"""Distinct name lists remembered per topic; beyond it the cache starts over (bounds memory)."""
LISTED = 10
"""Names of an incoming list quoted in a warning at most (a message may carry thousands)."""
MAX_ACCELERATION = 1e6
"""Largest |θ̈_d| [rad/s² | m/s²] accepted: beyond it the torques overflow, not move a robot."""
MAX_WRENCH = 1e9
"""Largest |component| of a tip wrench [N m | N] accepted, for the same reason."""


class Refusal(NamedTuple):
    """Why a message is refused: a counter ``key`` and a human ``detail``."""

    key: str
    detail: str


AccelPlan = Tuple[np.ndarray, np.ndarray]
"""(model indices, message indices) of the model joints an acceleration message names."""


@dataclass(frozen=True, eq=False)
class Config:
    """Everything the torque path reads, swapped as one reference (immutable but its caches)."""

    settings: Settings
    base_model: RobotModel
    model: RobotModel
    joints: Tuple[str, ...]
    out_index: np.ndarray
    frames: FrozenSet[str]
    q: np.ndarray
    v: np.ndarray
    a_zero: np.ndarray
    index: Dict[str, int]
    js_plans: Dict[Tuple[str, ...], Union[np.ndarray, Refusal]] = field(default_factory=dict)
    acc_plans: Dict[Tuple[str, ...], Union[AccelPlan, Refusal]] = field(default_factory=dict)


def load(settings: Settings, base_model: Optional[RobotModel] = None) -> Union[Config, str]:
    """
    Build the configuration for ``settings``; answer it or the reason it cannot be built.

    ``base_model`` (the payload-free model of the same description and frames) skips parsing
    the URDF again when only the payload or the timeouts changed.
    """
    from invdyn_ros.core.model import RobotModel
    try:
        if base_model is None:
            base_model = RobotModel.from_urdf_string(
                settings.robot_description, base_link=settings.base_link,
                tip_link=settings.tip_link, gravity=settings.gravity,
                strict_inertia=settings.strict_inertia)
        model = base_model if settings.payload is None else base_model.with_payload(
            *settings.payload)
        names = base_model.joint_names
        joints = settings.joints or names
        unknown = [j for j in joints if j not in names]
        if unknown:
            return (f'joints {_listed(unknown)}: not joints of the model '
                    f"'{base_model.robot_name}' (it has {', '.join(names)})")
        n = len(names)
        cfg = Config(settings=settings, base_model=base_model, model=model,
                     joints=tuple(joints),
                     out_index=np.array([names.index(j) for j in joints], dtype=np.intp),
                     frames=frozenset(base_model.link_names), q=np.zeros(n), v=np.zeros(n),
                     a_zero=np.zeros(n), index={j: i for i, j in enumerate(names)})
        # The first call of a kernel loads (or compiles) it: do it here, not on the first
        # message. Inside the try: a model whose numbers overflow is refused here.
        if model.tip_link is None:
            model.inverse_dynamics(cfg.q, cfg.v, cfg.a_zero)
        else:
            model.inverse_dynamics(cfg.q, cfg.v, cfg.a_zero, np.zeros(6))
            model.wrench_to_tip(cfg.q, np.zeros(6), base_model.base_link)
    except ValueError as err:  # URDFError, InertiaError, StateError all name the culprit
        return str(err)
    except Exception as err:  # noqa: B902 - a loader bug must not take the running node down
        return f'{type(err).__name__} while building the model: {err}'
    return cfg


_WARM_UP_URDF = (
    '<robot name="warm_up"><link name="base"/><link name="arm"><inertial><mass value="1"/>'
    '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
    '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')


def warm_up() -> None:
    """Load the URDF reader and the compiled kernels now, so the first real model is quick."""
    from invdyn_ros.core.model import RobotModel
    model = RobotModel.from_urdf_string(_WARM_UP_URDF, tip_link='arm')
    zero = np.zeros(1)
    model.inverse_dynamics(zero, zero, zero, np.zeros(6))
    model.wrench_to_tip(zero, np.zeros(6), 'base')


def _listed(names: Sequence[str]) -> str:
    """Return the first LISTED names of an untrusted list, comma-separated ('…' if more)."""
    shown = ', '.join(str(n) for n in names[:LISTED])
    return shown + ', …' if len(names) > LISTED else shown


_Plan = TypeVar('_Plan')


def _remember(cache: Dict[Tuple[str, ...], _Plan], key: Tuple[str, ...], plan: _Plan) -> _Plan:
    if len(cache) >= PLAN_CACHE_SIZE:
        cache.clear()
    cache[key] = plan
    return plan


def _duplicate(names: Sequence[str]) -> Optional[str]:
    seen = set()
    for name in names:
        if name in seen:
            return name
        seen.add(name)
    return None


def joint_state_plan(cfg: Config, key: Tuple[str, ...]) -> Union[np.ndarray, Refusal]:
    """Return, for each model joint, its index in a JointState ``name`` list (or a Refusal)."""
    dup = _duplicate(key)
    if dup is not None:
        return _remember(cfg.js_plans, key, Refusal(
            'duplicate_name', f"name '{dup[:100]}' repeats"))
    where = {name: i for i, name in enumerate(key)}
    missing = [j for j in cfg.model.joint_names if j not in where]
    if missing:
        return _remember(cfg.js_plans, key, Refusal(
            'missing_joint', f'model joint(s) {_listed(missing)} missing from name'))
    return _remember(cfg.js_plans, key, np.array(
        [where[j] for j in cfg.model.joint_names], dtype=np.intp))


def accel_plan(cfg: Config, key: Tuple[str, ...]) -> Union[AccelPlan, Refusal]:
    """Return (model indices, message indices) for ``joint_names`` of a JointTrajectory."""
    dup = _duplicate(key)
    if dup is not None:
        return _remember(cfg.acc_plans, key, Refusal(
            'malformed', f"joint_names: '{dup[:100]}' repeats"))
    pairs = [(cfg.index[name], i) for i, name in enumerate(key) if name in cfg.index]
    if not pairs:
        return _remember(cfg.acc_plans, key, Refusal(
            'malformed', f'joint_names [{_listed(key)}] name no model joint'))
    dst, src = zip(*pairs)
    return _remember(cfg.acc_plans, key, (np.array(dst, dtype=np.intp),
                                          np.array(src, dtype=np.intp)))


def accelerations(cfg: Config, msg: Any) -> Union[np.ndarray, Refusal]:
    """Return θ̈_d (n,) in model order from a trajectory_msgs/JointTrajectory, or a Refusal."""
    if not msg.points:
        return Refusal('malformed', 'no points')
    names = msg.joint_names
    acc = msg.points[0].accelerations
    if len(acc) != len(names):
        return Refusal('malformed', f'points[0].accelerations has {len(acc)} values for '
                                    f'{len(names)} joint_names')
    key = tuple(names)
    plan = cfg.acc_plans.get(key)
    if plan is None:
        plan = accel_plan(cfg, key)
    if isinstance(plan, Refusal):
        return plan
    given = np.frombuffer(acc, dtype=np.float64)[plan[1]]  # names the model has, only
    finite = np.isfinite(given)
    if not finite.all():
        bad = [names[plan[1][k]] for k in np.flatnonzero(~finite)]
        return Refusal('nonfinite', f'accelerations of {_listed(bad)} are NaN or inf')
    if np.abs(given).max() > MAX_ACCELERATION:
        return Refusal('overflow', f'an acceleration exceeds {MAX_ACCELERATION:g} '
                                   f'(largest {np.abs(given).max():g})')
    a = np.zeros(len(cfg.index))
    a[plan[0]] = given
    return a


def wrench(cfg: Config, msg: Any) -> Union[Tuple[Optional[str], np.ndarray], Refusal]:
    """
    Return (frame or None for the tip frame, (m, f)) from a geometry_msgs/WrenchStamped.

    The message's (force, torque) becomes (m, f) here: invdyn_ros orders wrenches angular first.
    """
    tip = cfg.model.tip_link
    if tip is None:
        return Refusal('no_tip_link', 'tip_link is not set, so a tip wrench has nowhere to act')
    f, m = msg.wrench.force, msg.wrench.torque
    w = np.array([m.x, m.y, m.z, f.x, f.y, f.z])
    if not np.all(np.isfinite(w)):
        return Refusal('nonfinite', f'wrench (torque, force) {w.tolist()} has NaN or inf')
    if np.abs(w).max() > MAX_WRENCH:
        return Refusal('overflow', f'wrench (torque, force) {w.tolist()} exceeds '
                                   f'{MAX_WRENCH:g} in a component')
    frame = msg.header.frame_id
    if frame in ('', tip):
        return None, w
    if frame not in cfg.frames:
        return Refusal('unknown_frame', f"frame_id '{frame}' is not a link of the model")
    return frame, w


def nonfinite_joints(names: Sequence[str], plan: np.ndarray, q: np.ndarray,
                     v: np.ndarray) -> str:
    """Name the model joints whose position or velocity is NaN/inf (for the warning)."""
    bad = [names[plan[k]] for k in range(len(plan))
           if not (np.isfinite(q[k]) and np.isfinite(v[k]))]
    if not bad:
        return 'positions and velocities are finite, a value computed from them is not'
    return f'position/velocity of {_listed(bad)} are NaN or inf'
