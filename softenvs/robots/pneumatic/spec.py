"""Physical parameters of the morphable-chamber pneumatic manipulator (seed 000) and its MJCF.

The robot is a serial chain: a rigid base piece, then ``n_segments`` soft segments of three
chambers each, separated by rigid connectors that carry the EM sensors. Each soft segment is
discretised into ``n_links`` rigid links joined by pairs of orthogonal bending hinges (x then y)
at the element midpoints (midpoint rule: a constant moment gives exactly constant curvature and the
tip error falls as 1/n_links^2). Joint stiffness is ``EI / (L / n_links)``; a non-extensible
central lumen means no axial or torsional joint. Each chamber is a fixed tendon over its segment's
hinges with coefficients equal to its moment arm projected on each hinge axis, driven by a motor
whose gear is the chamber area times 1e5 Pa/bar, so ``ctrl`` is the chamber pressure in bar and the
generalised force is the distributed bending moment ``p * A * r`` (N m).

Frames: the robot frame has its origin at the base sensor's mounting point, z along the
undeformed axis, chamber 1 of every segment along +x. The robot body hangs in the world through the
mounting rotation, so gravity bends it like the real horizontally mounted robot.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ...validate import N_LINKS_MAX, num
from ..menagerie import new_spec

BAR = 1e5  # Pa per bar


@dataclass(frozen=True)
class SegmentSpec:
    """One soft segment.

    length: undeformed length (m). EI: bending stiffness (N m^2), i.e. Young's modulus times the
    second moment of the section. chamber_area: pressurised area of one chamber's end face (m^2).
    moment_arm: distance from the neutral axis to the chamber's area centroid (m). mass: mass of
    the elastomer and the tubes running through it (kg). chamber_angle0: angle of chamber 1 about
    the segment axis (rad), chambers follow at +120 deg and +240 deg. damping: hinge damping
    (N m s/rad), used by dynamic stepping only. chamber_offsets: nominal rotation of chambers
    1-3 away from that even spacing (rad), e.g. seed 004's measured 132 deg separation of the
    bending planes is (0, +12 deg, -12 deg); (0, 0, 0) for the flagship.
    """

    length: float = num(0.022, "m", 1e-4, 1.0)
    EI: float = num(2.7e-4, "N m^2", 1e-7, 1.0)
    chamber_area: float = num(8.0e-6, "m^2", 0.0, 1e-2, lo_open=True)
    moment_arm: float = num(3.5e-3, "m", 0.0, 0.1)
    mass: float = num(2.5e-3, "kg", 1e-6, 10.0)
    chamber_angle0: float = num(0.0, "rad", -2 * math.pi, 2 * math.pi)
    damping: float = num(1.0e-3, "N m s/rad", 0.0, 10.0)
    radius: float = num(0.006, "m", 1e-4, 0.1)
    chamber_offsets: tuple = num((0.0, 0.0, 0.0), "rad", -math.pi, math.pi)

    def __post_init__(self):
        off = tuple(float(x) for x in self.chamber_offsets)  # a model file gives a list
        if len(off) != 3 or not all(math.isfinite(x) for x in off):
            raise ValueError(f"chamber_offsets must be 3 finite angles (rad), got "
                             f"{self.chamber_offsets!r}")
        object.__setattr__(self, "chamber_offsets", off)


@dataclass
class ModelOptions:
    """Edits that effects make to the model before it is compiled (the ``edit_model`` hook).

    chamber_gain (n_chambers,): multiplies each chamber's area. chamber_angle_offset
    (n_chambers,) rad: rotates each chamber about the axis. coupling: {(i, j): C}, C a 2x2 matrix:
    segment i's chamber tendons also put the moment C @ m_i on segment j (m_i: the moment on
    segment i). payload_mass: point mass at the distal tip (kg).
    """

    chamber_gain: np.ndarray
    chamber_angle_offset: np.ndarray
    coupling: dict = field(default_factory=dict)
    payload_mass: float = 0.0

    @classmethod
    def nominal(cls, robot: "RobotSpec") -> "ModelOptions":
        return cls(np.ones(robot.n_chambers), np.zeros(robot.n_chambers))


@dataclass(frozen=True)
class RobotSpec:
    """The whole manipulator.

    base_length: rigid piece between the base sensor and segment 1 (m). connector_length: rigid
    piece after each segment carrying that segment's tip sensor at its start (m); the last one is
    the tip piece. connector_mass: mass of each connector with its EM sensor (kg). n_links: links
    per soft segment (discretisation). mount_quat: rotation of the robot frame in the world (w, x,
    mount_roll: rotation of the robot about its own axis (rad); at 0 chamber 1 (+x) points down,
    along gravity. mount_pitch:
    inclination of the robot axis above the horizontal (rad); 0 is the paper's horizontal mount.
    p_max: top of the commanded pressure range (bar). timestep: physics step for dynamic mode (s).
    """

    segments: tuple[SegmentSpec, ...] = (SegmentSpec(), SegmentSpec())
    base_length: float = num(0.035, "m", 0.0, 1.0)
    connector_length: float = num(0.003, "m", 1e-4, 1.0)
    connector_mass: float = num(1.0e-3, "kg", 1e-6, 10.0)
    n_links: int = num(5, "", 1, N_LINKS_MAX, integer=True)
    mount_roll: float = num(0.0, "rad", -2 * math.pi, 2 * math.pi)
    mount_pitch: float = num(0.0, "rad", -2 * math.pi, 2 * math.pi)
    p_max: float = num(1.8, "bar", 0.0, 10.0, lo_open=True)
    timestep: float = num(5e-4, "s", 1e-5, 1e-2)
    name: str = "soft_pneumatic_2seg"

    kind = "pneumatic"

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def n_chambers(self) -> int:
        return 3 * len(self.segments)

    def replace(self, **kw) -> "RobotSpec":
        return dataclasses.replace(self, **kw)

    def replace_segment(self, i: int, **kw) -> "RobotSpec":
        segs = list(self.segments)
        segs[i] = dataclasses.replace(segs[i], **kw)
        return dataclasses.replace(self, segments=tuple(segs))

    @property
    def mount_quat(self) -> np.ndarray:
        """World orientation of the robot frame (w, x, y, z): axis horizontal, then pitch, roll."""
        q_lay = np.array([math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0])  # robot z -> world x
        q = np.zeros(4)
        # robot x -> world +z when roll = 0: extra rotation about robot z by -pi/2 + roll
        q_roll = np.array([math.cos((self.mount_roll) / 2), 0, 0, math.sin((self.mount_roll) / 2)])
        q_pitch = np.array([math.cos(-self.mount_pitch / 2), 0, math.sin(-self.mount_pitch / 2), 0])
        tmp = np.zeros(4)
        mujoco.mju_mulQuat(tmp, q_pitch, q_lay)
        mujoco.mju_mulQuat(q, tmp, q_roll)
        return q

    def tip_sensor_names(self) -> list[str]:
        return [f"seg{i + 1}_tip" for i in range(self.n_segments)]

    def chamber_directions(self, seg: int, angle_offsets=None) -> np.ndarray:
        """Unit vectors (3, 2) from the axis toward each chamber of segment ``seg``."""
        a0 = self.segments[seg].chamber_angle0
        off = np.asarray(self.segments[seg].chamber_offsets, float)
        if angle_offsets is not None:
            off = off + np.asarray(angle_offsets, float)
        ang = a0 + np.arange(3) * 2 * math.pi / 3 + off
        return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def one_segment() -> RobotSpec:
    """The single-segment variant (proximal segment only)."""
    return RobotSpec(segments=(SegmentSpec(),), name="soft_pneumatic_1seg")


def _cylinder_inertia(mass: float, radius: float, length: float) -> list[float]:
    ixx = mass * (3 * radius**2 + length**2) / 12.0
    izz = mass * radius**2 / 2.0
    return [ixx, ixx, izz]


def build_spec(robot: RobotSpec, opts: ModelOptions | None = None, *,
               exported: bool = False, scene: bool = True) -> mujoco.MjSpec:
    """Build the robot as an MjSpec, with the effects' edits in ``opts``.

    exported: keep the 0..p_max control range for the viewer; the package leaves controls
    unlimited because effects may produce effective pressures outside the command range.
    scene: add a light, a floor (no contacts) and a camera, as ``models_xml/*/scene.xml`` does.
    """
    opts = opts or ModelOptions.nominal(robot)
    gain = np.asarray(opts.chamber_gain, float)
    aoff = np.asarray(opts.chamber_angle_offset, float)
    coupling = opts.coupling

    spec, vis = new_spec(robot.name, robot.timestep)

    world = spec.worldbody
    if scene:
        add_scene(spec)
    base = world.add_body(name="base", quat=list(robot.mount_quat))
    base.add_site(name="base_sensor", size=[0.002, 0.002, 0.002], type=mujoco.mjtGeom.mjGEOM_BOX,
                  rgba=[0.2, 0.2, 0.9, 1])
    base.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[robot.segments[0].radius * 1.1, robot.base_length / 2, 0],
                  pos=[0, 0, robot.base_length / 2], rgba=[0.5, 0.5, 0.5, 1])

    joints: list[list[tuple[str, str]]] = []
    parent = base
    z0 = robot.base_length
    for si, seg in enumerate(robot.segments):
        h = seg.length / robot.n_links
        k = seg.EI / h
        m_link = seg.mass / robot.n_links
        seg_joints = []
        # first link: from segment start to the first hinge (half element), rigidly on the parent
        body = parent.add_body(name=f"seg{si + 1}_start", pos=[0, 0, z0])
        body.mass = max(m_link / 2, 1e-7)
        body.ipos = [0, 0, h / 4]
        body.inertia = _cylinder_inertia(body.mass, seg.radius, h / 2)
        body.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[seg.radius, h / 4, 0], pos=[0, 0, h / 4], rgba=[0.9, 0.6, 0.2, 0.8])
        pos = h / 2
        for li in range(robot.n_links):
            last = li == robot.n_links - 1
            ln = h / 2 if last else h
            child = body.add_body(name=f"seg{si + 1}_link{li + 1}", pos=[0, 0, pos])
            # alternate the hinge order node by node so the x-then-y bias of serial hinges
            # cancels between neighbours (keeps the 120 deg symmetry of the workspace)
            order = ("x", "y") if li % 2 == 0 else ("y", "x")
            for ax in order:
                child.add_joint(name=f"seg{si + 1}_b{ax}{li + 1}", type=mujoco.mjtJoint.mjJNT_HINGE,
                                axis=[1, 0, 0] if ax == "x" else [0, 1, 0], stiffness=[k, 0, 0],
                                damping=seg.damping)
            mass = m_link / 2 if last else m_link
            child.mass = mass
            child.ipos = [0, 0, ln / 2]
            child.inertia = _cylinder_inertia(mass, seg.radius, ln)
            child.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                           size=[seg.radius, ln / 2, 0], pos=[0, 0, ln / 2],
                           rgba=[0.9, 0.6, 0.2, 0.8])
            seg_joints.append((f"seg{si + 1}_bx{li + 1}", f"seg{si + 1}_by{li + 1}"))
            body = child
            pos = ln
        joints.append(seg_joints)
        # connector: rigid piece with the segment's tip sensor at its start
        conn = body.add_body(name=f"seg{si + 1}_connector", pos=[0, 0, pos])
        extra = opts.payload_mass if si == robot.n_segments - 1 else 0.0
        conn.mass = robot.connector_mass + extra
        conn.ipos = [0, 0, robot.connector_length / 2]
        conn.inertia = _cylinder_inertia(conn.mass, seg.radius, robot.connector_length)
        conn.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[seg.radius * 1.05, robot.connector_length / 2, 0],
                      pos=[0, 0, robot.connector_length / 2], rgba=[0.3, 0.3, 0.3, 1])
        conn.add_site(name=f"seg{si + 1}_tip", size=[0.0015, 0.0015, 0.0015],
                      type=mujoco.mjtGeom.mjGEOM_BOX, rgba=[0.9, 0.1, 0.1, 1])
        parent = conn
        z0 = robot.connector_length

    # chambers: fixed tendons over the hinges, motors with gear = area * 1e5 (ctrl in bar)
    for si, seg in enumerate(robot.segments):
        dirs = robot.chamber_directions(si, aoff[3 * si:3 * si + 3])
        for ci in range(3):
            idx = 3 * si + ci
            d = dirs[ci]
            # moment that bends the segment away from the chamber, per unit force: r * (d x z)
            m_own = seg.moment_arm * np.array([d[1], -d[0]])
            ten = spec.add_tendon(name=f"chamber{idx + 1}")
            targets = [(si, m_own)]
            for (i, j), C in coupling.items():
                if i == si:
                    targets.append((j, np.asarray(C, float) @ m_own))
            for sj, mvec in targets:
                for jx, jy in joints[sj]:
                    if abs(mvec[0]) > 0:
                        ten.wrap_joint(jx, float(mvec[0]))
                    if abs(mvec[1]) > 0:
                        ten.wrap_joint(jy, float(mvec[1]))
            act = spec.add_actuator(name=f"p{idx + 1}", target=f"chamber{idx + 1}",
                                    trntype=mujoco.mjtTrn.mjTRN_TENDON)
            act.gear = [seg.chamber_area * gain[idx] * BAR, 0, 0, 0, 0, 0]
            act.gainprm[0] = 1.0
            if exported:
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                act.ctrlrange = [0.0, robot.p_max]
            else:
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    # EM-sensor-like sensors, relative to the base sensor frame
    for name in ["base_sensor"] + robot.tip_sensor_names():
        spec.add_sensor(name=f"{name}_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=name,
                        reftype=mujoco.mjtObj.mjOBJ_SITE, refname="base_sensor")
        spec.add_sensor(name=f"{name}_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=name,
                        reftype=mujoco.mjtObj.mjOBJ_SITE, refname="base_sensor")
    return spec


def add_scene(spec: mujoco.MjSpec) -> None:
    """Light, floor and a camera looking at the robot from its side (the scene.xml content)."""
    w = spec.worldbody
    w.add_light(name="key", pos=[0.05, -0.3, 0.3], dir=[-0.1, 1, -1])
    w.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.3, 0.3, 0.01],
               pos=[0, 0, -0.08], rgba=[0.85, 0.85, 0.85, 1], contype=0, conaffinity=0)
    w.add_camera(name="side", pos=[0.045, -0.22, 0.0], xyaxes=[1, 0, 0, 0, 0, 1])


def build_model(robot: RobotSpec, opts: ModelOptions | None = None) -> mujoco.MjModel:
    return build_spec(robot, opts).compile()
