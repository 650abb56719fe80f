# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
URDF → RobotModel: safe XML, strict element checks, yourdfpy, tree checks, fixed-joint lumping.

yourdfpy fills gaps with defaults (a missing ``ixx`` becomes 1.0), so every number it would default
is first checked here on the raw XML, and every error names the link or joint at fault. What real
vendors' files get wrong but Pinocchio and KDL accept (a ``<mimic>`` on a fixed joint or of a joint
that does not exist, an impossible inertia when ``strict_inertia`` is off) is fixed up and
reported: each fix is one :class:`~invdyn_ros.errors.URDFWarning`, and the model keeps their texts
(``warnings``).
"""
import io
import math
import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Set, Tuple, TypeVar, Union
import warnings
from xml.etree import ElementTree

from invdyn_ros.core.inertia import (
    check_inertia, compound, nearest_psd, psd_tolerance, rotated_inertia, spatial_inertia_at,
)
from invdyn_ros.core.spatial import inv_T
from invdyn_ros.description.xmlsafe import parse_xml
from invdyn_ros.errors import InertiaError, StateError, URDFError, URDFWarning
import numpy as np
import numpy.typing as npt
import yourdfpy  # type: ignore[import-untyped]

Array = npt.NDArray[np.float64]
# yourdfpy has no type hints: its Robot, Link and Joint objects are Any here.
Joint = Any
Link = Any
Part = Tuple[float, Array, Array]
"""(mass [kg], CoM (3,) [m], inertia about the CoM (3, 3) [kg m²]), in a body's frame."""
Model = TypeVar('Model')

MOVABLE = {'revolute': 0, 'continuous': 0, 'prismatic': 1}
# No robot is a million metres or kilograms across: larger numbers are typos that would only
# surface later as an overflow far from the element that caused it.
MAX_MAGNITUDE = 1e6
UNSUPPORTED = ('planar', 'floating')
_INERTIA_KEYS = ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz')


def read_urdf_file(path: Union[str, 'os.PathLike[str]']) -> bytes:
    """Return the bytes of a URDF file (decoded later by its XML declaration), or URDFError."""
    try:
        return Path(path).read_bytes()
    except OSError as err:
        raise URDFError(f"cannot read URDF file '{path}': {err}") from None


def _floats(text: Optional[str], count: int, where: str,
            default: Optional[str] = None) -> List[float]:
    text = default if text is None else text
    if text is None:
        raise URDFError(f'{where} is missing')
    try:
        # float() also takes '1_0' (= 10): no digit separators in a robot description.
        if '_' in text:
            raise ValueError(text)
        values = [float(x) for x in text.split()]
    except ValueError:
        raise URDFError(f"{where} is not a number list: '{text}'") from None
    if len(values) != count:
        raise URDFError(f"{where} needs {count} numbers, got '{text}'")
    if not all(np.isfinite(values)):
        raise URDFError(f"{where} is not finite: '{text}'")
    if any(abs(x) > MAX_MAGNITUDE for x in values):
        raise URDFError(f"{where} is out of range (|x| > {MAX_MAGNITUDE:g}): '{text}'")
    return values


def _check_origin(elem: Optional[ElementTree.Element], where: str) -> None:
    if elem is not None:
        _floats(elem.get('xyz'), 3, f'{where} <origin xyz>', '0 0 0')
        _floats(elem.get('rpy'), 3, f'{where} <origin rpy>', '0 0 0')


def _check_link(link: ElementTree.Element) -> None:
    where = f"link '{link.get('name')}':"
    inertial = link.find('inertial')
    if inertial is None:
        return
    _check_origin(inertial.find('origin'), where)
    mass = inertial.find('mass')
    if mass is None:
        raise URDFError(f'{where} <inertial> has no <mass>')
    _floats(mass.get('value'), 1, f'{where} <mass value>')
    inertia = inertial.find('inertia')
    if inertia is None:
        raise URDFError(f'{where} <inertial> has no <inertia>')
    for key in _INERTIA_KEYS:
        _floats(inertia.get(key), 1, f'{where} <inertia {key}>')


def _check_joint(joint: ElementTree.Element) -> None:
    name = joint.get('name')
    where = f"joint '{name}':"
    kind = joint.get('type')
    if kind in UNSUPPORTED:
        raise URDFError(f"{where} type '{kind}' is not supported (fixed-base trees of "
                        'revolute, continuous, prismatic and fixed joints only)')
    if kind not in MOVABLE and kind != 'fixed':
        raise URDFError(f"{where} unknown joint type '{kind}'")
    for tag in ('parent', 'child'):
        elem = joint.find(tag)
        if elem is None or not elem.get('link'):
            raise URDFError(f'{where} <{tag} link=...> is missing')
    _check_origin(joint.find('origin'), where)
    axis = joint.find('axis')
    if kind in MOVABLE and axis is not None:
        xyz = _floats(axis.get('xyz'), 3, f'{where} <axis xyz>', '1 0 0')
        if np.linalg.norm(xyz) < 1e-9:
            raise URDFError(f'{where} <axis xyz> is zero')
    mimic = joint.find('mimic')
    if mimic is not None:
        # Even a tag that is then ignored (on a fixed joint) holds no NaN or absurd number.
        if kind != 'fixed' and not mimic.get('joint'):
            raise URDFError(f'{where} <mimic> has no joint attribute')
        _floats(mimic.get('multiplier'), 1, f'{where} <mimic multiplier>', '1')
        _floats(mimic.get('offset'), 1, f'{where} <mimic offset>', '0')


def _check_elements(root: ElementTree.Element) -> None:
    if root.tag != 'robot':
        raise URDFError(f'root element is <{root.tag}>, expected <robot>')
    if not root.get('name'):
        raise URDFError('<robot> has no name attribute')
    if root.find('link') is None:
        raise URDFError(f"robot '{root.get('name')}' has no <link>")
    seen: Dict[str, Set[str]] = {'link': set(), 'joint': set()}
    for tag, check in (('link', _check_link), ('joint', _check_joint)):
        for elem in root.findall(tag):
            name = elem.get('name')
            if not name:
                raise URDFError(f'a <{tag}> has no name attribute')
            if name in seen[tag]:
                raise URDFError(f"{tag} '{name}' is defined twice")
            seen[tag].add(name)
            check(elem)


def _drop_mimics(root: ElementTree.Element, notes: List[str]) -> None:
    """
    Remove the <mimic> tags that Pinocchio and KDL ignore, noting each in ``notes``.

    A fixed joint has nothing to mimic with; a mimic of a joint that does not exist (a typo) leaves
    its joint independent, i.e. actuated. A mimic of a joint that exists stays, and the tree checks
    refuse it if that joint is fixed or outside the model.
    """
    names = {joint.get('name') for joint in root.findall('joint')}
    for joint in root.findall('joint'):
        mimic = joint.find('mimic')
        if mimic is None:
            continue
        name, target = joint.get('name'), mimic.get('joint')
        if joint.get('type') == 'fixed':
            notes.append(f"joint '{name}': <mimic> on a fixed joint is ignored")
        elif target not in names:
            notes.append(f"joint '{name}': <mimic> names joint '{target}', which does not "
                         f"exist; '{name}' is an independent (actuated) joint")
        else:
            continue
        joint.remove(mimic)


def _load_yourdfpy(root: ElementTree.Element) -> Any:
    data = ElementTree.tostring(root)
    try:
        return yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as err:  # yourdfpy raises assorted types; name it, do not crash.
        raise URDFError(f'yourdfpy could not read the robot description: {err}') from None


def _tree(robot: Any) -> Tuple[Dict[str, List[Joint]], Dict[str, Joint]]:
    links = {link.name for link in robot.links}
    children: Dict[str, List[Joint]] = {name: [] for name in links}
    parent_joint: Dict[str, Joint] = {}
    for joint in robot.joints:
        for role, link in (('parent', joint.parent), ('child', joint.child)):
            if link not in links:
                raise URDFError(f"joint '{joint.name}': {role} link '{link}' does not exist")
        if joint.child in parent_joint:
            raise URDFError(f"link '{joint.child}' has two parents: joints "
                            f"'{parent_joint[joint.child].name}' and '{joint.name}'")
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)
    return children, parent_joint


def _find_cycle(parent_joint: Dict[str, Joint], link: str) -> List[str]:
    names: List[str] = []
    seen: Set[str] = set()
    while link not in seen:
        seen.add(link)
        joint = parent_joint[link]
        names.append(joint.name)
        link = joint.parent
    return names


def _pick_base(robot: Any, children: Dict[str, List[Joint]], parent_joint: Dict[str, Joint],
               base_link: Optional[str]) -> str:
    names: List[str] = [link.name for link in robot.links]
    if base_link is not None:
        if base_link not in children:
            raise URDFError(f"base_link '{base_link}' is not a link of robot '{robot.name}'")
        return base_link
    roots = [name for name in names if name not in parent_joint]
    if not roots:
        cycle = ', '.join(f"'{j}'" for j in _find_cycle(parent_joint, names[0]))
        raise URDFError(f'joints {cycle} form a cycle: the URDF has no root link')
    if len(roots) > 1:
        raise URDFError('the URDF has several root links (' + ', '.join(f"'{r}'" for r in roots)
                        + '): connect them with joints or choose one with base_link')
    reached: Set[str] = set()
    stack = [roots[0]]
    while stack:
        link = stack.pop()
        reached.add(link)
        stack.extend(j.child for j in children[link])
    for name in names:
        if name not in reached:
            cycle = ', '.join(f"'{j}'" for j in _find_cycle(parent_joint, name))
            raise URDFError(f"joints {cycle} form a cycle through link '{name}'")
    return roots[0]


def _link_inertia(link: Link, strict: bool, notes: List[str]) -> Optional[Array]:
    """
    Return a link's inertia about its CoM (inertial frame) as the model uses it, None if massless.

    Refuses what no body can have (URDFError naming the link). An inertia that is not positive
    semi-definite beyond rounding is refused too, or with ``strict`` off replaced by the nearest
    valid one and noted.
    """
    inertial = link.inertial
    if inertial is None:
        return None
    where = f"link '{link.name}': "
    inertia = np.asarray(inertial.inertia, dtype=float)
    try:
        check_inertia(float(inertial.mass), inertia, where, psd=strict)
    except InertiaError as err:
        raise URDFError(str(err)) from None
    moments = np.linalg.eigvalsh(inertia)
    if strict or moments[0] >= -psd_tolerance(inertia):
        return inertia
    fixed = nearest_psd(inertia)
    change = float(np.linalg.norm(fixed - inertia))
    share = (f'{100.0 * change / moments[-1]:.3g} % of its largest principal moment'
             if moments[-1] > 0.0 else 'it is now zero')
    notes.append(f'{where}<inertia> is not positive semi-definite (smallest eigenvalue '
                 f'{moments[0]:.3g}): replaced by the nearest valid inertia (negative principal '
                 f'moments set to zero), a change of {change:.3g} kg m^2 ({share})')
    return fixed


def _link_parts(link: Link, inertia: Optional[Array], T_body_link: Array) -> Optional[Part]:
    """(mass, com, I_com) of a link in its body's frame, or None for a massless link."""
    if inertia is None:
        return None
    inertial = link.inertial
    T_link_inertial = np.eye(4) if inertial.origin is None else inertial.origin
    T = T_body_link @ T_link_inertial
    return float(inertial.mass), T[:3, 3], rotated_inertia(inertia, T[:3, :3].T)


def _effort(joint: Any) -> float:
    """Return a joint's ``<limit effort>`` [N m | N], inf where it gives none or 0."""
    effort = None if joint.limit is None else joint.limit.effort
    return float(effort) if effort else math.inf


def model_from_urdf_string(cls: Callable[..., Model], xml: Union[str, bytes],
                           base_link: Optional[str] = None, tip_link: Optional[str] = None,
                           gravity: Sequence[float] = (0.0, 0.0, -9.81),
                           strict_inertia: bool = True, stacklevel: int = 2) -> Model:
    """
    Build ``cls`` (RobotModel) from URDF text: see RobotModel.from_urdf_string.

    Each fix-up of the description is issued as a URDFWarning once the model is built (with
    ``stacklevel`` as warnings.warn takes it, 2: this function's caller), and handed to ``cls`` as
    ``warnings``: the ``<mimic>`` ones, then the inertias, each in document
    order.
    """
    try:
        g = np.asarray(gravity, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise StateError(f'gravity must be 3 finite numbers [m/s²], got {gravity!r}') from None
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise StateError(f'gravity must be 3 finite numbers [m/s²], got {g.tolist()}')
    root = parse_xml(xml)
    _check_elements(root)
    notes: List[str] = []
    _drop_mimics(root, notes)
    robot = _load_yourdfpy(root).robot
    children, parent_joint = _tree(robot)
    base = _pick_base(robot, children, parent_joint, base_link)
    links = {link.name: link for link in robot.links}
    # Every link, modelled or not (above base_link), holds no impossible inertia.
    inertias = {name: _link_inertia(link, strict_inertia, notes) for name, link in links.items()}

    # Depth-first from the base, children in document order: body k's parent index is < k.
    link_frames: Dict[str, Tuple[int, Array]] = {base: (-1, np.eye(4))}
    bodies: List[Dict[str, Any]] = []
    parts: List[List[Part]] = []
    stack = list(reversed(children[base]))
    while stack:
        joint = stack.pop()
        if joint.child in link_frames:  # only reachable from a base_link that sits on a cycle
            cycle = ', '.join(f"'{j}'" for j in _find_cycle(parent_joint, joint.child))
            raise URDFError(f"joints {cycle} form a cycle through link '{joint.child}'")
        body, T_body_parent = link_frames[joint.parent]
        T_origin = np.eye(4) if joint.origin is None else joint.origin
        T_body_child = T_body_parent @ T_origin
        if joint.type == 'fixed':
            link_frames[joint.child] = (body, T_body_child)
        else:
            axis = np.asarray(joint.axis, dtype=float)
            bodies.append({'joint': joint, 'parent': body, 'axis': axis / np.linalg.norm(axis),
                           'M': inv_T(T_body_child)})
            parts.append([])
            link_frames[joint.child] = (len(bodies) - 1, np.eye(4))
        stack.extend(reversed(children[joint.child]))
    if not bodies:
        raise URDFError(f"robot '{robot.name}': no movable joint below base link '{base}'")
    link_inertials: Dict[str, Optional[Part]] = {}
    for name, (body, T_body_link) in link_frames.items():
        part = _link_parts(links[name], inertias[name], T_body_link)
        link_inertials[name] = part
        if part is not None and body >= 0:
            parts[body].append(part)

    index = {b['joint'].name: k for k, b in enumerate(bodies)}
    actuated = [b['joint'].name for b in bodies if b['joint'].mimic is None]
    src, mul, off = _mimic_map(bodies, index, actuated)
    if tip_link is not None and tip_link not in link_frames:
        raise URDFError(f"tip_link '{tip_link}' is not a link of robot '{robot.name}' below "
                        f"base link '{base}'")
    G = np.array([spatial_inertia_at(*compound(p)) if p else np.zeros((6, 6)) for p in parts])
    model = cls(
        robot_name=robot.name, joint_names=actuated, base_link=base, tip_link=tip_link,
        gravity=g, body_joints=[b['joint'].name for b in bodies],
        parent=[b['parent'] for b in bodies],
        jtype=[MOVABLE[b['joint'].type] for b in bodies], src=src, mul=mul, off=off,
        axis=[b['axis'] for b in bodies], R_home=[b['M'][:3, :3] for b in bodies],
        p_home=[b['M'][:3, 3] for b in bodies], G=G, link_frames=link_frames,
        link_inertials=link_inertials, warnings=tuple(notes),
        effort_limits=[_effort(bodies[index[name]]['joint']) for name in actuated])
    for note in notes:
        warnings.warn(note, URDFWarning, stacklevel=stacklevel)
    return model


def _mimic_map(bodies: List[Dict[str, Any]], index: Dict[str, int],
               actuated: List[str]) -> Tuple[List[int], List[float], List[float]]:
    """Resolve mimic chains to (src, mul, off): θ_k = mul_k q[src_k] + off_k."""
    column = {name: i for i, name in enumerate(actuated)}
    src: List[int] = []
    mul: List[float] = []
    off: List[float] = []
    for body in bodies:
        joint, m, o = body['joint'], 1.0, 0.0
        chain: List[str] = []
        while joint.mimic is not None:
            chain.append(joint.name)
            target = joint.mimic.joint
            if target in chain:
                raise URDFError(f"joint '{chain[0]}': mimic joints "
                                + ', '.join(f"'{c}'" for c in chain) + ' form a cycle')
            if target not in index:
                raise URDFError(f"joint '{joint.name}': mimics joint '{target}', which is not a "
                                'movable joint of the model')
            m, o = m * joint.mimic.multiplier, o + m * joint.mimic.offset
            joint = bodies[index[target]]['joint']
        src.append(column[joint.name])
        mul.append(m)
        off.append(o)
    return src, mul, off
