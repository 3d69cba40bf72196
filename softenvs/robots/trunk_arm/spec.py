"""Physical parameters of the trunk-like arm of seed 003 and its MJCF, built with mjSpec.

The arm (Truby, Della Santina, Rus 2020, after Katzschmann et al. 2019) hangs from its base:
three extensible Dragon Skin 30 segments in series, each with four fluidic elastomer actuators
(FEAs) in a cross and a kirigami piezoresistive strip over each actuator, and a motion-capture
frame {S_i} at each segment's end. Inflation pressures are 0-120 kPa.

Model. Each segment of rest length L0 is ``n_links`` rigid links. At each of the ``n_links``
nodes (element midpoints, midpoint rule, as in the flagship) sit one axial slide joint
(extension) and two bending hinges (x, y; their order alternates node by node). Stiffnesses are
those of an elastic rod discretised into elements of length h = L0/n_links:
hinge k_b = EI/h (N m/rad), slide k_a = EA/h (N/m), so n_links elements in series give the
segment's bending compliance L0/EI and axial compliance L0/EA.

Actuators. Actuator j of a segment sits at angle alpha_j = (j-1) 90 deg about the axis from local
x (actuator 1 at +x, under the first, "circle", sensor; Section II-B) at ``moment_arm`` r from the
axis. Its pressure p acts on the chamber's effective end area A: an axial force F = p A at the
offset r (cos alpha, sin alpha). Each actuator is a *fixed tendon* over its own segment's joints
with coefficients (r sin alpha) on the x hinges, (-r cos alpha) on the y hinges and 1 on the
slides, so the tendon force F gives the joint torques of the distributed bending moment r x F and
the axial force F on every node: inflating actuators 1, 2, 3, 4 bends the segment towards
-x, -y, +x, +y and lengthens it (Section IV-A, delta_L > 0 during bending). The tendon drives a
motor with gear = A x 1e3 Pa/kPa, so ``ctrl`` is the pressure in **kPa**.

Sensors. Each kirigami strip is a spatial tendon through sites on the segment's surface (radius
d) over its actuator, one per link (at the link's middle) plus the segment's two ends: its length
is the strip length l (m) the sensor model (``sensors.py``) turns into a resistance and a
voltage. Each segment end carries a site ``seg{i}_tip`` (the motion-capture frame {S_i}: z
tangent to the backbone, x towards the first sensor) with framepos/framequat sensors relative
to the base frame ``base_sensor`` ({S_0}).

Damping. Every joint's damping is stiffness-proportional (Rayleigh) c = beta k, with
``beta_s`` (s) chosen so that the arm's first swinging mode has a damping ratio of about 0.3:
the arm visibly swings after a step in dynamic mode and has settled to about 1 % within the
2 s settle time of the quasi-static protocol. The ``dynamics`` effect lowers it.

Numbers. The paper gives no dimensions, stiffnesses or areas. The defaults are plausible for
Dragon Skin 30 segments of the arm of Fig. 1 (5 cm scale bar): lengths 110/100/90 mm, radii
14/12.5/11 mm (a tapering trunk), 0.7 of the section solid at 1080 kg/m^3; EA from about
0.6 MPa (Dragon Skin 30's 100 % modulus) on that section, EI from about 0.3 MPa (the chamber
walls soften bending); effective chamber areas that bend S1/S2/S3 by about 35/60/85 deg at
120 kPa against gravity. They are plausible values, not read from the paper; fit them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ...validate import N_LINKS_MAX, num
from ..menagerie import new_spec

KPA = 1e3  # Pa per kPa
N_ACT = 4
ACT_ANGLES = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi])
SENSOR_DESIGNS = ("circle", "45/-45", "1D", "0/90")  # kirigami cut over actuators 1..4


@dataclass(frozen=True)
class SegmentSpec:
    """One extensible soft segment.

    length: rest length L0 (m). radius: cross-section radius d (m): the strips lie at d and
    Algorithm 1 uses it. EI: bending stiffness (N m^2). EA: axial stiffness (N). chamber_area:
    effective end area of one actuator's chamber (m^2). moment_arm: distance of the chamber's
    area centroid from the axis (m). mass: mass of the silicone and tubing (kg).
    """

    length: float = num(0.10, "m", 1e-3, 1.0)
    radius: float = num(0.0125, "m", 1e-3, 0.2)
    EI: float = num(4.0e-3, "N m^2", 1e-6, 100.0)
    EA: float = num(200.0, "N", 0.1, 1e6)
    chamber_area: float = num(8.0e-5, "m^2", 0.0, 1e-2, lo_open=True)
    moment_arm: float = num(7.5e-3, "m", 0.0, 0.2)
    mass: float = num(0.037, "kg", 1e-5, 10.0)


def _scaled(length: float, radius: float) -> SegmentSpec:
    """A segment scaled from the 12.5 mm one: EI ~ d^4, EA, area, mass ~ d^2 (mass also ~ L)."""
    s = radius / 0.0125
    return SegmentSpec(length=length, radius=radius, EI=4.0e-3 * s**4, EA=200.0 * s**2,
                       chamber_area=8.0e-5 * s**2, moment_arm=7.5e-3 * s,
                       mass=1080.0 * 0.7 * math.pi * radius**2 * length)


DEFAULT_SEGMENTS = (_scaled(0.11, 0.014), _scaled(0.10, 0.0125), _scaled(0.09, 0.011))


@dataclass
class ModelOptions:
    """Edits that effects make before the model is compiled (the ``edit_model`` hook).

    damping_scale: multiplies every joint's damping (``dynamics``). mass_scale: multiplies the
    mass and inertia of every body of the arm (``dynamics``: e.g. fluid in the chambers).
    payload_mass: point mass at the last segment's end (kg).
    """

    damping_scale: float = 1.0
    mass_scale: float = 1.0
    payload_mass: float = 0.0

    @classmethod
    def nominal(cls, robot: "RobotSpec") -> "ModelOptions":
        return cls()


@dataclass(frozen=True)
class RobotSpec:
    """The whole arm.

    segments: the three segments, base to tip. connector_length / connector_mass: thickness (m,
    drawn and used for its inertia only) and mass (kg) of the end cap with the motion-capture
    markers at each segment's end; kinematically it sits at the junction. n_links: links per
    segment. beta_s: stiffness-proportional damping time (s), joint damping = beta_s x stiffness.
    p_max: top of the pressure range (kPa). timestep: physics step of dynamic mode (s).
    base_height: height of the base frame above the floor (m); the arm hangs along -z of the
    world, so the robot's z (the undeformed axis) points down.
    """

    segments: tuple[SegmentSpec, ...] = DEFAULT_SEGMENTS
    connector_length: float = num(0.008, "m", 1e-4, 1.0)
    connector_mass: float = num(0.010, "kg", 1e-5, 10.0)
    n_links: int = num(4, "", 1, N_LINKS_MAX, integer=True)
    beta_s: float = num(0.27, "s", 0.0, 100.0)
    p_max: float = num(120.0, "kPa", 0.0, 1000.0, lo_open=True)
    timestep: float = num(1e-3, "s", 1e-5, 1e-2)
    base_height: float = num(0.45, "m", 0.0, 10.0)
    name: str = "trunk_arm"

    kind = "trunk"

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def n_chambers(self) -> int:
        return N_ACT * len(self.segments)

    def replace(self, **kw) -> "RobotSpec":
        return dataclasses.replace(self, **kw)

    def replace_segment(self, i: int, **kw) -> "RobotSpec":
        segs = list(self.segments)
        segs[i] = dataclasses.replace(segs[i], **kw)
        return dataclasses.replace(self, segments=tuple(segs))

    @property
    def L0(self) -> np.ndarray:
        return np.array([s.length for s in self.segments])

    @property
    def d(self) -> np.ndarray:
        return np.array([s.radius for s in self.segments])

    def tip_sensor_names(self) -> list[str]:
        return [f"seg{i + 1}_tip" for i in range(self.n_segments)]

    def strip_names(self) -> list[str]:
        return [f"strip{i + 1}" for i in range(self.n_chambers)]

    def strip_rest_lengths(self) -> np.ndarray:
        """Rest length of each strip (m): its segment's rest length (they span the segment)."""
        return np.repeat(self.L0, N_ACT)


def _cylinder_inertia(mass: float, radius: float, length: float) -> list[float]:
    ixx = mass * (3 * radius**2 + length**2) / 12.0
    return [ixx, ixx, mass * radius**2 / 2.0]


def build_spec(robot: RobotSpec, opts: ModelOptions | None = None, *,
               exported: bool = False, scene: bool = True) -> mujoco.MjSpec:
    """The arm as an MjSpec with the effects' edits in ``opts``.

    exported: keep the 0..p_max (kPa) control range for the viewer; the package leaves controls
    unlimited (effects may map commands outside the range). scene: add light, floor, camera.
    """
    opts = opts or ModelOptions.nominal(robot)
    if robot.n_links < 1:
        raise ValueError(f"n_links must be >= 1, got {robot.n_links}")
    spec, vis = new_spec(robot.name, robot.timestep)

    if scene:
        add_scene(spec, robot)
    # robot frame: z along the hanging axis (world -z), x along world x
    base = spec.worldbody.add_body(name="base", pos=[0, 0, robot.base_height], quat=[0, 1, 0, 0])
    base.add_site(name="base_sensor", size=[0.004, 0.004, 0.004], type=mujoco.mjtGeom.mjGEOM_BOX,
                  rgba=[0.2, 0.2, 0.9, 1])
    base.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[robot.segments[0].radius * 1.4, 0.005, 0], pos=[0, 0, -0.005],
                  rgba=[0.4, 0.4, 0.4, 1])

    ms = float(opts.mass_scale)
    joints: list[list[str]] = []
    strips: list[list[list[str]]] = []
    parent, z0 = base, 0.0
    for si, seg in enumerate(robot.segments):
        n = robot.n_links
        h = seg.length / n
        kb, ka = seg.EI / h, seg.EA / h
        m_link = seg.mass / n
        sj: list[str] = []
        sites: list[list[str]] = [[] for _ in range(N_ACT)]

        def strip_sites(body, z, tag):
            for j in range(N_ACT):
                a = ACT_ANGLES[j]
                nm = f"seg{si + 1}_strip{j + 1}_{tag}"
                body.add_site(name=nm, pos=[seg.radius * math.cos(a), seg.radius * math.sin(a), z],
                              size=[0.0015, 0, 0], rgba=[0.1, 0.7, 0.2, 1], group=3)
                sites[j].append(nm)

        body = parent.add_body(name=f"seg{si + 1}_start", pos=[0, 0, z0])
        body.mass = ms * max(m_link / 2, 1e-7)
        body.ipos = [0, 0, h / 4]
        body.inertia = _cylinder_inertia(body.mass, seg.radius, h / 2)
        body.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[seg.radius, h / 4, 0], pos=[0, 0, h / 4], rgba=[0.85, 0.8, 0.7, 0.9])
        strip_sites(body, 0.0, "a")
        strip_sites(body, h / 4, "m0")
        pos = h / 2
        for li in range(n):
            last = li == n - 1
            ln = h / 2 if last else h
            child = body.add_body(name=f"seg{si + 1}_link{li + 1}", pos=[0, 0, pos])
            child.add_joint(name=f"seg{si + 1}_ext{li + 1}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                            axis=[0, 0, 1], stiffness=[ka, 0, 0],
                            damping=opts.damping_scale * robot.beta_s * ka)
            order = ("x", "y") if li % 2 == 0 else ("y", "x")
            for ax in order:
                child.add_joint(name=f"seg{si + 1}_b{ax}{li + 1}", type=mujoco.mjtJoint.mjJNT_HINGE,
                                axis=[1, 0, 0] if ax == "x" else [0, 1, 0], stiffness=[kb, 0, 0],
                                damping=opts.damping_scale * robot.beta_s * kb)
            sj += [f"seg{si + 1}_ext{li + 1}", f"seg{si + 1}_bx{li + 1}", f"seg{si + 1}_by{li + 1}"]
            child.mass = ms * (m_link / 2 if last else m_link)
            child.ipos = [0, 0, ln / 2]
            child.inertia = _cylinder_inertia(child.mass, seg.radius, ln)
            child.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                           size=[seg.radius, ln / 2, 0], pos=[0, 0, ln / 2],
                           rgba=[0.85, 0.8, 0.7, 0.9])
            strip_sites(child, ln / 2, f"m{li + 1}")
            body, pos = child, ln
        joints.append(sj)
        # end cap with the markers: its mass sits at the junction (segments are glued end to
        # end, so {S_i} is both segment i's end and segment i+1's start, as eq. (2) needs)
        conn = body.add_body(name=f"seg{si + 1}_connector", pos=[0, 0, pos])
        extra = opts.payload_mass if si == robot.n_segments - 1 else 0.0
        conn.mass = ms * robot.connector_mass + extra
        conn.ipos = [0, 0, 0]
        conn.inertia = _cylinder_inertia(conn.mass, seg.radius, robot.connector_length)
        conn.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[seg.radius * 1.1, robot.connector_length / 2, 0],
                      pos=[0, 0, 0], rgba=[0.3, 0.3, 0.3, 1])
        conn.add_site(name=f"seg{si + 1}_tip", size=[0.003, 0.003, 0.003],
                      type=mujoco.mjtGeom.mjGEOM_BOX, rgba=[0.9, 0.1, 0.1, 1])
        strip_sites(conn, 0.0, "b")
        strips.append(sites)
        parent, z0 = conn, 0.0

    # actuators: fixed tendons over the segment's joints, motors with gear = area * 1e3 (kPa)
    for si, seg in enumerate(robot.segments):
        r = seg.moment_arm
        for j in range(N_ACT):
            idx = N_ACT * si + j
            a = ACT_ANGLES[j]
            ten = spec.add_tendon(name=f"chamber{idx + 1}")
            for nm in joints[si]:
                if "_ext" in nm:
                    ten.wrap_joint(nm, 1.0)
                elif "_bx" in nm and abs(math.sin(a)) > 1e-12:
                    ten.wrap_joint(nm, r * math.sin(a))
                elif "_by" in nm and abs(math.cos(a)) > 1e-12:
                    ten.wrap_joint(nm, -r * math.cos(a))
            act = spec.add_actuator(name=f"p{idx + 1}", target=f"chamber{idx + 1}",
                                    trntype=mujoco.mjtTrn.mjTRN_TENDON)
            act.gear = [seg.chamber_area * KPA, 0, 0, 0, 0, 0]
            act.gainprm[0] = 1.0
            if exported:
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                act.ctrlrange = [0.0, robot.p_max]
            else:
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    # kirigami strips: spatial tendons over each actuator
    for si in range(robot.n_segments):
        for j in range(N_ACT):
            ten = spec.add_tendon(name=f"strip{N_ACT * si + j + 1}", width=0.001,
                                  rgba=[0.1, 0.6, 0.2, 1])
            for nm in strips[si][j]:
                ten.wrap_site(nm)

    for name in ["base_sensor"] + robot.tip_sensor_names():
        spec.add_sensor(name=f"{name}_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=name,
                        reftype=mujoco.mjtObj.mjOBJ_SITE, refname="base_sensor")
        spec.add_sensor(name=f"{name}_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=name,
                        reftype=mujoco.mjtObj.mjOBJ_SITE, refname="base_sensor")
    for nm in robot.strip_names():
        spec.add_sensor(name=f"{nm}_length", type=mujoco.mjtSensor.mjSENS_TENDONPOS,
                        objtype=mujoco.mjtObj.mjOBJ_TENDON, objname=nm)
    return spec


def add_scene(spec: mujoco.MjSpec, robot: RobotSpec | None = None) -> None:
    """Light, floor (no contacts) and the side camera, as models_xml/trunk_arm/scene.xml has."""
    w = spec.worldbody
    w.add_light(name="key", pos=[0.3, -0.6, 0.9], dir=[-0.3, 0.6, -0.9])
    w.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.6, 0.6, 0.01],
               pos=[0, 0, 0], rgba=[0.85, 0.85, 0.85, 1], contype=0, conaffinity=0)
    w.add_camera(name="side", pos=[0.0, -0.95, 0.28], xyaxes=[1, 0, 0, 0, 0, 1])


def build_model(robot: RobotSpec, opts: ModelOptions | None = None) -> mujoco.MjModel:
    return build_spec(robot, opts).compile()
