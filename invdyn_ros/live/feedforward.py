# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The rclpy-free half of invdyn_node: a loaded configuration, built once per model.

A :class:`Config` bundles validated settings with the models built from them and every buffer
the torque path (:mod:`invdyn_ros.live.torque_path`) writes per message: the joint vectors, the
held inputs, the output messages' CDR bytes, and the caches of message layouts and joint-name
plans. One reference swap replaces all of it at once, so a message is answered by the old model
or the new one, whole. Units: q [rad | m], v [rad/s | m/s], a [rad/s² | m/s²], τ [N m | N];
wrenches are (m [N m], f [N]).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import threading
from typing import Any, Callable, Dict, FrozenSet, List, Optional, Tuple, TYPE_CHECKING, Union

from invdyn_ros.errors import ParametersError
from invdyn_ros.live import cdr
from invdyn_ros.live import terms as terms_mod
from invdyn_ros.live.effort_limits import EffortLimits
from invdyn_ros.live.joint_map import JointMap, listed
from invdyn_ros.live.settings import Settings
import numpy as np

if TYPE_CHECKING:  # the model (and numba with it) loads when a configuration is built
    from invdyn_ros.core.model import RobotModel
    from invdyn_ros.description.parameters import ModelParameters

LAYOUT_CACHE_SIZE = 32
"""Distinct message layouts remembered per topic; beyond it the cache starts over."""

Build = Callable[..., 'RobotModel']
"""RobotModel.from_urdf_string or a stand-in (:class:`invdyn_ros.live.builder.ModelBuilder`)."""


class LayoutCache:
    """Per-topic entries found by walking a message, looked up by length and structural bytes."""

    def __init__(self, size: int = LAYOUT_CACHE_SIZE) -> None:
        self._by_size: Dict[int, List[Any]] = {}
        self._count = 0
        self._limit = size

    def find(self, buf: bytes) -> Any:
        """Return the cached entry whose layout matches ``buf``, or None."""
        for entry in self._by_size.get(len(buf), ()):
            if entry.layout.matches(buf):
                return entry
        return None

    def add(self, entry: Any) -> Any:
        """Remember ``entry`` (it has a ``layout``) and return it."""
        if self._count >= self._limit:
            self._by_size.clear()
            self._count = 0
        self._by_size.setdefault(entry.layout.size, []).append(entry)
        self._count += 1
        return entry


@dataclass(frozen=True, eq=False)
class Config:
    """Everything the torque path reads, swapped as one reference (immutable but its buffers)."""

    settings: Settings
    base_model: RobotModel
    model: RobotModel
    joints: Tuple[str, ...]
    """The output order (the ``joints`` parameter, or the model's)."""
    out_index: np.ndarray
    frames: FrozenSet[str]
    q: np.ndarray
    v: np.ndarray
    a_zero: np.ndarray
    names: JointMap
    """Plans of message name lists onto the model joints."""
    torques: cdr.Template
    """feedforward_torques: a JointState with ``joints`` and effort."""
    command: Optional[cdr.Template]
    """The effort_command_topic's Float64MultiArray, when that parameter is set."""
    held_a: np.ndarray
    held_w: np.ndarray
    w_scratch: np.ndarray
    js_layouts: LayoutCache = field(default_factory=LayoutCache)
    acc_layouts: LayoutCache = field(default_factory=LayoutCache)
    wrench_layouts: LayoutCache = field(default_factory=LayoutCache)
    terms: Optional[terms_mod.Terms] = None
    """What the published torque sums (feedforward_terms), prepared for ``model``."""
    file_parameters: Optional[ModelParameters] = None
    """The model_parameters_file as read (None: no file); reused until the file is set again."""
    limits: Optional[EffortLimits] = None
    """The URDF's effort limits as effort_limits asks (None: off, or the URDF gives none)."""

    @property
    def index(self) -> Dict[str, int]:
        """Return {model joint: its index in q}."""
        return self.names.index


def model_arguments(settings: Settings) -> Tuple[str, Dict[str, Any]]:
    """Return (URDF text, keyword arguments) of the base model ``settings`` describe."""
    kwargs: Dict[str, Any] = {'base_link': settings.base_link, 'tip_link': settings.tip_link,
                              'gravity': settings.gravity,
                              'strict_inertia': settings.strict_inertia}
    if settings.use_urdf_dynamics:  # only when asked: a cached build without it stays valid
        kwargs['urdf_dynamics'] = True
    return settings.robot_description, kwargs


PARAMETERS_FILE = 'model_parameters_file'
"""The parameter, and the start of the reasons, when the parameters file is the culprit."""


class LoadRefusal(str):
    """
    Why a configuration is not built: the text, and ``parameter``, the one at fault.

    A str, so that it is logged and answered as the reason; ``parameter`` is what the node
    counts it under (``<parameter>/invalid``) and how it words a start that fails.
    """

    parameter: str

    def __new__(cls, parameter: str, text: str) -> 'LoadRefusal':
        """Return ``text`` as the refusal of ``parameter``."""
        out = super().__new__(cls, text)
        out.parameter = parameter
        return out


FILE_READ_TIMEOUT = 2.0
"""Seconds :func:`read_parameters_file` waits for a read (a hung network file system)."""
_reading = threading.Lock()
"""Held while a read runs: one that never returns blocks no more than one thread."""


JOINT_TYPES = ('revolute', 'prismatic')
"""The names of RobotModel's joint types (``bodies.jtype`` 0 and 1)."""


def joint_kinds(model: RobotModel) -> Tuple[Tuple[str, str], ...]:
    """Return (name, 'revolute' | 'prismatic') of each joint of q, in the model's order."""
    kinds = dict(zip(model.body_joints, model.bodies.jtype))
    return tuple((name, JOINT_TYPES[int(kinds[name])]) for name in model.joint_names)


def update_problem(policy: str, running: RobotModel, new: RobotModel) -> str:
    """
    Return why ``new`` may not replace ``running`` under ``description_updates``, or ''.

    ``same_joints`` accepts a model whose joints of q have the same names, types and order
    (another tool, payload, inertia or link length); ``first`` accepts none; ``any`` all.
    """
    if policy == 'any':
        return ''
    if policy == 'first':
        return "description_updates is 'first': the first model stays for the node's life"
    old, now = joint_kinds(running), joint_kinds(new)
    if old == now:
        return ''
    if len(old) != len(now):
        diff = f'it has {len(now)} joints, the running model {len(old)}'
    else:
        k = next(i for i, (a, b) in enumerate(zip(old, now)) if a != b)
        diff = (f'its joint {k + 1} is {now[k][0]!r} ({now[k][1]}), the running '
                f"model's {old[k][0]!r} ({old[k][1]})")
    return f"description_updates is 'same_joints': {diff}"


def read_parameters_file(settings: Settings) -> Union[ModelParameters, LoadRefusal]:
    """
    Read ``settings.model_parameters_file`` on a thread of its own; answer it or the refusal.

    The caller (a parameter service, a topic callback) waits at most FILE_READ_TIMEOUT; a read
    still running then is refused, and so is every read until it returns. What is read is
    bounded as :meth:`ModelParameters.from_yaml` says (1 MiB, regular files only).
    """
    from invdyn_ros.description.parameters import ModelParameters
    path = settings.model_parameters_file
    if not _reading.acquire(blocking=False):
        return LoadRefusal(PARAMETERS_FILE, f'{PARAMETERS_FILE}: {path}: refused: an '
                           'earlier read has not returned yet')
    answer: List[Union[ModelParameters, LoadRefusal]] = []

    def read() -> None:
        try:
            answer.append(ModelParameters.from_yaml(path, settings.model_parameters_dirs))
        except ValueError as err:   # ParametersError names the path and the rule broken
            answer.append(LoadRefusal(PARAMETERS_FILE, f'{PARAMETERS_FILE}: {err}'))
        except Exception as err:  # noqa: B902 - e.g. RecursionError on nesting; quote nothing
            answer.append(LoadRefusal(PARAMETERS_FILE, f'{PARAMETERS_FILE}: {path}: '
                                      f'{type(err).__name__} while reading it'))
        finally:
            _reading.release()
    worker = threading.Thread(target=read, name='invdyn_file_read', daemon=True)
    worker.start()
    worker.join(FILE_READ_TIMEOUT)
    if not answer:
        return LoadRefusal(PARAMETERS_FILE, f'{PARAMETERS_FILE}: {path}: refused: not read '
                           f'within {FILE_READ_TIMEOUT:g} s')
    return answer[0]


def with_file(base_model: RobotModel, params: ModelParameters) -> RobotModel:
    """
    Return ``base_model`` with a parameters file's values; raise ParametersError naming it.

    The file must be for the model's robot; over a model that holds the URDF's dynamics tags
    (``use_urdf_dynamics``) the file's joints and links replace the URDF's, one by one.
    """
    if params.robot != base_model.robot_name:
        raise ParametersError(f"{params.source}: robot '{params.robot}' is not this model's "
                              f"robot '{base_model.robot_name}'")
    from invdyn_ros.description.parameters import ModelParameters
    urdf = base_model.parameters
    if isinstance(urdf, ModelParameters):  # the URDF's tags (use_urdf_dynamics)
        params = urdf.merged(params)
    return base_model.with_parameters(params)


def _file_model(settings: Settings, base_model: RobotModel, known: Optional[ModelParameters]
                ) -> Tuple[RobotModel, Optional[ModelParameters]]:
    path = settings.model_parameters_file
    if not path:
        return base_model, None
    if known is None or known.source != path:
        from invdyn_ros.description.parameters import ModelParameters
        known = ModelParameters.from_yaml(path, settings.model_parameters_dirs)
    return with_file(base_model, known), known


def load(settings: Settings, base_model: Optional[RobotModel] = None,
         build: Optional[Build] = None,
         file_parameters: Optional[ModelParameters] = None) -> Union[Config, LoadRefusal]:
    """
    Build the configuration for ``settings``; answer it or the reason it cannot be built.

    ``base_model`` (the payload-free, file-free model of the same description, frames and
    ``use_urdf_dynamics``) skips parsing the URDF again when only the payload, the parameters
    file or the timeouts changed; ``build`` parses it (RobotModel.from_urdf_string by default;
    the node builds in a child process). ``file_parameters``, when its source is the
    ``model_parameters_file`` path, is used instead of reading the file again. A refusal names
    the parameter at fault (:class:`LoadRefusal`).
    """
    from invdyn_ros.core.model import RobotModel
    try:
        if base_model is None:
            xml, kwargs = model_arguments(settings)
            base_model = (build or RobotModel.from_urdf_string)(xml, **kwargs)
        try:
            tuned, file_parameters = _file_model(settings, base_model, file_parameters)
        except ValueError as err:  # ParametersError, InertiaError: they name file and field
            return LoadRefusal(PARAMETERS_FILE, f'{PARAMETERS_FILE}: {err}')
        model = tuned if settings.payload is None else tuned.with_payload(*settings.payload)
        names = base_model.joint_names
        joints = settings.joints or names
        unknown = [j for j in joints if j not in names]
        if unknown:
            return LoadRefusal('joints', f'joints {listed(unknown)}: not joints of the model '
                               f"'{base_model.robot_name}' (it has {', '.join(names)})")
        n = len(names)
        command = None
        if settings.effort_command_topic:
            command = cdr.float64_multiarray_template(len(joints), 'joints')
        cfg = Config(settings=settings, base_model=base_model, model=model,
                     joints=tuple(joints),
                     out_index=np.array([names.index(j) for j in joints], dtype=np.intp),
                     frames=frozenset(base_model.link_names), q=np.zeros(n), v=np.zeros(n),
                     a_zero=np.zeros(n), names=JointMap(names),
                     torques=cdr.joint_state_template(joints), command=command,
                     held_a=np.zeros(n), held_w=np.zeros(6), w_scratch=np.zeros(6),
                     terms=terms_mod.prepare(model, settings.feedforward_terms),
                     file_parameters=file_parameters,
                     limits=EffortLimits.of(model, settings.effort_limits))
        # The first call of a kernel loads (or compiles) it: do it here, not on the first
        # message. Inside the try: a model whose numbers overflow is refused here.
        w0 = None if model.tip_link is None else np.zeros(6)
        terms_mod.feedforward_torques(cfg, cfg.q, cfg.v, cfg.a_zero, w0)
        terms_mod.feedforward_torques(cfg, cfg.q, cfg.v, cfg.a_zero, w0, cfg.v)
        if model.tip_link is not None:
            model.wrench_to_tip(cfg.q, np.zeros(6), base_model.base_link)
    except ValueError as err:  # URDFError, InertiaError, StateError all name the culprit
        return LoadRefusal('robot_description', str(err))
    except Exception as err:  # noqa: B902 - a loader bug must not take the running node down
        return LoadRefusal('robot_description', f'{type(err).__name__} while building the '
                           f'model: {err}')
    return cfg


def warm_up_model() -> RobotModel:
    """
    Return a one-joint model whose calls load (or compile) the kernels every model runs.

    It is built from its arrays (one revolute joint about z, unit inertia, a tip frame), not
    from a URDF, so that the URDF reader is not loaded into the node.
    """
    from invdyn_ros.core.model import RobotModel
    eye4 = np.eye(4)
    return RobotModel(
        robot_name='warm_up', joint_names=['j'], base_link='base', tip_link='arm',
        gravity=(0.0, 0.0, -9.81), body_joints=['j'], parent=[-1], jtype=[0], src=[0],
        mul=[1.0], off=[0.0], axis=[np.array([0.0, 0.0, 1.0])], R_home=[np.eye(3)],
        p_home=[np.zeros(3)], G=np.eye(6)[None], link_frames={'base': (-1, eye4),
                                                              'arm': (0, eye4)})


def warm_up() -> None:
    """Load the kernels of the node's single-state calls now, so that the first model is quick."""
    model = warm_up_model()
    zero = np.zeros(1)
    model.inverse_dynamics(zero, zero, zero, np.zeros(6))
    model.wrench_to_tip(zero, np.zeros(6), 'base')
