# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The model-parameters file: joint friction, rotor inertia (armature) and link inertials.

A YAML file of format version 1 (see doc/parameters_file.md)::

    invdyn_model_parameters: 1
    robot: panda
    joints:
      panda_joint7:
        friction: {coulomb: 0.25, viscous: 0.02, offset: 0.0, velocity_scale: 0.01}
        armature: 0.0
    links:
      panda_link7: {mass: 0.73, com: [0.01, 0.01, 0.08], inertia: [ixx, ixy, ixz, iyy, iyz, izz]}

Friction on joint j is τ_f = coulomb·tanh(v / velocity_scale) + viscous·v + offset [N m | N],
v [rad/s | m/s]; armature [kg m² | kg] adds armature·a to τ and to M's diagonal. A link entry
replaces that link's URDF ``<inertial>``: mass [kg], com [m] in the link frame, inertia
[kg m²] about the CoM in link-frame axes. Every field is checked; each error names the file,
the joint or link and the field.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
import re
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

from invdyn_ros.core.inertia import check_inertia, psd_tolerance
from invdyn_ros.description.safe_file import read_bounded
from invdyn_ros.errors import InertiaError, ParametersError
import numpy as np

FORMAT_VERSION = 1
DEFAULT_VELOCITY_SCALE = 0.01
"""tanh's velocity scale [rad/s | m/s] when a file gives none: Coulomb friction is within 2 % of
its full value from 0.023 rad/s on, and smooth through zero (no chattering at rest)."""
MAX_COEFFICIENT = 1e6
"""Largest friction coefficient or armature accepted: beyond it the value is a unit slip."""
_TOP = ('invdyn_model_parameters', 'robot', 'joints', 'links')
_JOINT = ('friction', 'armature')
_FRICTION = ('coulomb', 'viscous', 'offset', 'velocity_scale')
_LINK = ('mass', 'com', 'inertia')


_MARK = re.compile(r'^invdyn_model_parameters[ \t]*:', re.M)
"""The top-level key that makes a file a model-parameters file, at the start of a line."""


def _parameters_text(data: bytes, where: str) -> str:
    """Return ``data`` as text if it is a parameters file; refuse it quoting nothing of it."""
    try:
        text = data.decode('utf-8-sig')
    except UnicodeDecodeError:
        raise ParametersError(f'{where}: refused: not UTF-8 text') from None
    if not _MARK.search(text):
        raise ParametersError(f'{where}: refused: not a model-parameters file (no top-level '
                              f'invdyn_model_parameters: {FORMAT_VERSION} line)')
    return text


@dataclass(frozen=True)
class Friction:
    """τ_f(v) = coulomb·tanh(v / velocity_scale) + viscous·v + offset, in N m (or N)."""

    coulomb: float = 0.0
    viscous: float = 0.0
    offset: float = 0.0
    velocity_scale: float = DEFAULT_VELOCITY_SCALE

    def torque(self, v: Union[float, np.ndarray]) -> Union[float, np.ndarray]:
        """Return τ_f at joint velocity ``v`` [rad/s | m/s]."""
        speed = np.asarray(v, dtype=float)
        tau: Union[float, np.ndarray] = (self.coulomb * np.tanh(speed / self.velocity_scale)
                                         + self.viscous * speed + self.offset)
        return tau


@dataclass(frozen=True)
class JointParameters:
    """What a joint adds to the rigid-body torque: friction and reflected rotor inertia."""

    friction: Friction = field(default_factory=Friction)
    armature: float = 0.0


@dataclass(frozen=True)
class LinkInertial:
    """A link's inertial: mass [kg], com (3,) [m] in the link frame, inertia (6,) about the CoM."""

    mass: float
    com: Tuple[float, float, float]
    inertia: Tuple[float, float, float, float, float, float]

    def matrix(self) -> np.ndarray:
        """Return the 3x3 rotational inertia [kg m²] about the CoM, link-frame axes."""
        ixx, ixy, ixz, iyy, iyz, izz = self.inertia
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class ModelParameters:
    """The contents of one model-parameters file (or of a URDF's dynamics tags)."""

    robot: str
    joints: Mapping[str, JointParameters] = field(default_factory=dict)
    links: Mapping[str, LinkInertial] = field(default_factory=dict)
    source: Optional[str] = None
    """Where the values came from (a path, or 'URDF <dynamics>'), for messages and diagnostics."""

    @classmethod
    def from_yaml(cls, path: Union[str, Path],
                  allowed_dirs: Sequence[Union[str, Path]] = ()) -> ModelParameters:
        """
        Read and check a parameters file; raise ParametersError naming file, item and field.

        The path is untrusted (a parameter any graph participant may set): it is read as
        :func:`~invdyn_ros.description.safe_file.read_bounded` reads (a regular file of at most
        1 MiB, inside ``allowed_dirs`` when given), and a file without a top-level
        ``invdyn_model_parameters:`` line is refused before it is parsed, quoting nothing of it:
        only a file that says it is one has its keys and items named in errors.
        """
        import yaml
        where = str(path)
        text = _parameters_text(read_bounded(path, allowed_dirs), where)
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as err:   # its text shows the file's lines: say where, not what
            mark = getattr(err, 'problem_mark', None)
            at = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
            problem = getattr(err, 'problem', None)
            raise ParametersError(f'{where}: not valid YAML{at}'
                                  + (f': {problem}' if problem else '')) from None
        if not isinstance(data, dict) or 'invdyn_model_parameters' not in data:
            raise ParametersError(f'{where}: refused: not a model-parameters file (no top-level '
                                  'invdyn_model_parameters key)')
        return cls.from_dict(data, where)

    @classmethod
    def from_dict(cls, data: Any, where: str = 'model parameters') -> ModelParameters:
        """Check the mapping of a parameters file (as YAML loads it); see :meth:`from_yaml`."""
        top = _mapping(data, where, _TOP)
        version = top.get('invdyn_model_parameters')
        if version != FORMAT_VERSION:
            raise ParametersError(f'{where}: invdyn_model_parameters must be {FORMAT_VERSION} '
                                  f'(the format version), got {version!r}')
        robot = top.get('robot')
        if not isinstance(robot, str) or not robot:
            raise ParametersError(f'{where}: robot must be the URDF robot name, got {robot!r}')
        joints = {}
        for name, item in _mapping(top.get('joints') or {}, f'{where}: joints').items():
            joints[str(name)] = _joint(item, f'{where}: joints.{name}')
        links = {}
        for name, item in _mapping(top.get('links') or {}, f'{where}: links').items():
            links[str(name)] = _link(item, f'{where}: links.{name}')
        return cls(robot=robot, joints=joints, links=links, source=where)

    def to_dict(self) -> Dict[str, Any]:
        """Return the mapping :meth:`from_dict` reads back to an equal object."""
        joints = {name: {'friction': {k: float(getattr(p.friction, k)) for k in _FRICTION},
                         'armature': float(p.armature)} for name, p in self.joints.items()}
        links = {name: {'mass': float(li.mass), 'com': [float(x) for x in li.com],
                        'inertia': [float(x) for x in li.inertia]}
                 for name, li in self.links.items()}
        out: Dict[str, Any] = {'invdyn_model_parameters': FORMAT_VERSION, 'robot': self.robot,
                               'joints': joints}
        if links:
            out['links'] = links
        return out

    def to_yaml(self, path: Union[str, Path]) -> None:
        """Write the file (readable by :meth:`from_yaml`), replacing ``path`` atomically."""
        import yaml
        target = Path(path)
        tmp = target.with_name(f'.{target.name}.tmp')
        tmp.write_text(yaml.safe_dump(self.to_dict(), sort_keys=False), encoding='utf-8')
        tmp.replace(target)

    def merged(self, override: ModelParameters) -> ModelParameters:
        """Return these values with ``override``'s joints and links replacing theirs."""
        return ModelParameters(robot=self.robot, joints={**self.joints, **override.joints},
                               links={**self.links, **override.links},
                               source=override.source)


def _mapping(data: Any, where: str, allowed: Optional[Sequence[str]] = None) -> Dict[Any, Any]:
    if not isinstance(data, dict):
        raise ParametersError(f'{where}: expected a mapping, got {type(data).__name__}')
    if allowed is not None:
        unknown = sorted(str(k) for k in data if k not in allowed)
        if unknown:
            raise ParametersError(f'{where}: unknown key {", ".join(unknown)} (known: '
                                  f'{", ".join(allowed)})')
    return data


def _number(value: Any, where: str, minimum: Optional[float] = None,
            strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParametersError(f'{where}: must be a number, got {value!r}')
    out = float(value)
    if not math.isfinite(out) or abs(out) > MAX_COEFFICIENT:
        raise ParametersError(f'{where}: must be finite and within +-{MAX_COEFFICIENT:g}, '
                              f'got {value!r}')
    if minimum is not None and (out < minimum or (strict and out == minimum)):
        sign = '>' if strict else '>='
        raise ParametersError(f'{where}: must be {sign} {minimum:g}, got {out:g}')
    return out


def _numbers(value: Any, n: int, where: str) -> Tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ParametersError(f'{where}: must be a list of {n} numbers, got {value!r}')
    return tuple(_number(x, f'{where}[{i}]') for i, x in enumerate(value))


def _joint(item: Any, where: str) -> JointParameters:
    data = _mapping(item, where, _JOINT)
    fr = _mapping(data.get('friction') or {}, f'{where}.friction', _FRICTION)
    friction = Friction(
        coulomb=_number(fr.get('coulomb', 0.0), f'{where}.friction.coulomb', 0.0),
        viscous=_number(fr.get('viscous', 0.0), f'{where}.friction.viscous', 0.0),
        offset=_number(fr.get('offset', 0.0), f'{where}.friction.offset'),
        velocity_scale=_number(fr.get('velocity_scale', DEFAULT_VELOCITY_SCALE),
                               f'{where}.friction.velocity_scale', 0.0, strict=True))
    armature = _number(data.get('armature', 0.0), f'{where}.armature', 0.0)
    return JointParameters(friction=friction, armature=armature)


def _link(item: Any, where: str) -> LinkInertial:
    data = _mapping(item, where, _LINK)
    missing = [k for k in _LINK if k not in data]
    if missing:
        raise ParametersError(f'{where}: missing {", ".join(missing)}')
    mass = _number(data['mass'], f'{where}.mass', 0.0, strict=True)
    com = _numbers(data['com'], 3, f'{where}.com')
    inertia = _numbers(data['inertia'], 6, f'{where}.inertia')
    link = LinkInertial(mass=mass, com=(com[0], com[1], com[2]),
                        inertia=(inertia[0], inertia[1], inertia[2], inertia[3], inertia[4],
                                 inertia[5]))
    try:
        check_inertia(mass, link.matrix(), f'{where}.inertia: ')
    except InertiaError as err:
        raise ParametersError(str(err)) from None
    # Unlike a URDF's (CAD exports often miss it), a file's inertia must be one that a mass
    # distribution can have: its principal moments satisfy I1 + I2 ≥ I3.
    moments = np.linalg.eigvalsh(link.matrix())
    if moments[0] + moments[1] < moments[2] - psd_tolerance(link.matrix()):
        raise ParametersError(
            f'{where}.inertia: principal moments {", ".join(f"{m:.4g}" for m in moments)} '
            'kg m^2 break the triangle inequality (I1 + I2 >= I3): no mass distribution has '
            'them')
    return link


_DRAKE = '{http://drake.mit.edu}'


def from_urdf(xml: Union[str, bytes], where: str = 'URDF') -> ModelParameters:
    """
    Return the joint terms a URDF states: ``<dynamics damping friction>`` and Drake's rotor tags.

    ``<joint><dynamics damping="d" friction="f"/>`` gives viscous = d [N m s/rad | N s/m] and
    coulomb = f [N m | N]; Drake's ``<transmission><actuator><drake:rotor_inertia value="J"/>
    <drake:gear_ratio value="r"/>`` on a joint gives armature = r²·J. Only movable joints count.
    Values are checked as in a parameters file; errors name the joint and the attribute.
    """
    from invdyn_ros.description.xmlsafe import parse_xml
    root = parse_xml(xml)
    robot = root.get('name') or ''
    found: Dict[str, Dict[str, float]] = {}
    for joint in root.iter('joint'):
        name, dyn = joint.get('name') or '', joint.find('dynamics')
        if dyn is None or joint.get('type') in (None, 'fixed'):
            continue
        here = f"{where}: joint '{name}' <dynamics>"
        values = found.setdefault(name, {})
        for attr, key in (('damping', 'viscous'), ('friction', 'coulomb')):
            if dyn.get(attr) is not None:
                values[key] = _number(_float_attr(dyn.get(attr), f'{here} {attr}'),
                                      f'{here} {attr}', 0.0)
    for trans in root.iter('transmission'):
        driven, actuator = trans.find('joint'), trans.find('actuator')
        if driven is None or actuator is None:
            continue
        inertia = actuator.find(f'{_DRAKE}rotor_inertia')
        ratio = actuator.find(f'{_DRAKE}gear_ratio')
        if inertia is None:
            continue
        here = f"{where}: transmission '{trans.get('name')}'"
        rotor = _number(_float_attr(inertia.get('value'), f'{here} drake:rotor_inertia'),
                        f'{here} drake:rotor_inertia', 0.0)
        gear = 1.0
        if ratio is not None:
            gear = _number(_float_attr(ratio.get('value'), f'{here} drake:gear_ratio'),
                           f'{here} drake:gear_ratio')
        found.setdefault(driven.get('name') or '', {})['armature'] = gear * gear * rotor
    joints = {name: JointParameters(
        friction=Friction(coulomb=v.get('coulomb', 0.0), viscous=v.get('viscous', 0.0)),
        armature=v.get('armature', 0.0)) for name, v in found.items()}
    return ModelParameters(robot=robot, joints=joints, source=f'{where} <dynamics>')


def _float_attr(text: Optional[str], where: str) -> float:
    try:
        return float(text if text is not None else '')
    except ValueError:
        raise ParametersError(f'{where}: must be a number, got {text!r}') from None
