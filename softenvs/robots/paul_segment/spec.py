"""Physical parameters of one PAUL segment (seed 001) and its MJCF, built with mujoco.MjSpec.

PAUL hangs from its base: the robot frame has its origin at the centre of the base face, z along
the undeformed axis pointing down (along gravity), bladder 1 along +x, bladders 2 and 3 at +120 and
+240 deg. The segment is a cast-silicone cylinder, 100 mm of soft body plus a 25 mm rigid
connector (the seed: "each segment is 100 mm long, weighs 187 g"; "with one segment, PAUL is
125 mm long and weighs 187 g"). Its tracked tip (the camera beacon) is the end face of the soft
body.

Discretisation as in the flagship (softenvs/robots/pneumatic/spec.py): ``n_links`` rigid links
joined at the element midpoints by two orthogonal bending hinges (stiffness ``EI / h``, h = L /
n_links) and an axial slide (stiffness ``EA / h``: silicone stretches under its bladders' push and
under the weight it carries). Each bladder is a fixed tendon over the hinges (coefficients: its
moment arm projected on each hinge axis) and the slides (coefficient 1), driven by a motor of gear
``A_b * 1e5``: ``ctrl`` is the bladder's gauge pressure in bar and the generalised forces are the
bending moment ``p A_b r_b`` and the axial push ``p A_b``.

The three stretch sensors are spatial tendons through sites on the surface: each conductive
rubber cord is bonded in a U (down the groove over its bladder at +delta, across the end face and
back up at -delta), so the tendon length is the cord's length on the simulated body.

Extra non-actuated segments (the seed's load tests, effect ``payload``) hang below the connector:
the same soft body without bladders, plus their own connector.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ...validate import N_LINKS_MAX, num
from ..menagerie import new_spec
from .pneumatics import BAR, PneumaticSpec


@dataclass(frozen=True)
class SegmentSpec:
    """The soft body of one segment (cast TinSil 80-15 silicone; values not in the seed are
    chosen and documented here).

    length: soft body length (m), seed 100 mm. mass: soft body mass (kg); with the
    connector it makes the seed's 187 g. radius: outer radius (m). EI: bending stiffness (N m^2),
    chosen so that one bladder inflated for 1000 ms bends the tip about 45 mm sideways, which
    makes the seed's workspace ("a 10 cm square") — E ~ 0.35 MPa on the hollowed section. EA:
    axial stiffness (N), chosen so that all three bladders inflated for 1000 ms lengthen the
    segment by about 12 mm (soft segments with free chambers lengthen 10-30 %). bladder_area:
    pressurised end area of one bladder (m^2). bladder_arm: distance from the axis to the
    bladder's area centroid (m). bladder_angle0: angle of bladder 1 about the axis (rad).
    damping: hinge damping (N m s/rad), chosen so a pressure step overshoots by about 5 %
    (damping ratio ~0.7 on the first bending mode; silicone loss); axial_damping (N s/m): damping
    ratio ~0.2 of one element's axial mode. Damping acts in dynamic stepping only.
    """

    length: float = num(0.100, "m", 1e-3, 1.0)
    mass: float = num(0.150, "kg", 1e-4, 10.0)
    radius: float = num(0.0275, "m", 1e-3, 0.2)
    EI: float = num(0.060, "N m^2", 1e-5, 100.0)
    EA: float = num(1000.0, "N", 1.0, 1e6)
    bladder_area: float = num(4.0e-4, "m^2", 0.0, 1e-2, lo_open=True)
    bladder_arm: float = num(0.014, "m", 0.0, 0.2)
    bladder_angle0: float = num(0.0, "rad", -2 * math.pi, 2 * math.pi)
    damping: float = num(0.12, "N m s/rad", 0.0, 100.0)
    axial_damping: float = num(15.0, "N s/m", 0.0, 1e4)


@dataclass(frozen=True)
class SensorSpec:
    """The conductive-rubber stretch cords and their readout (seed section 3.1).

    radius: radius of the grooves the cords are bonded in (m), the segment surface. half_angle:
    half the angular width of the U (rad). prestrain: strain of the cord when the segment is at
    rest (1), the seed inserts them "into the pre-stressed segment to ensure no dead zone".
    r_free: resistance of the unstretched cord (ohm). gauge: negative piezoresistive gauge
    factor, R = r_free (1 - gauge * strain) (1). supply_v: divider supply (V), seed 24 V.
    r_series: series resistor (ohm), seed 10 kOhm. The INA (seed: model 3221) reads the voltage
    across the cord. noise_v: standard deviation of the reading's noise (V). r_free and gauge are
    not in the seed: chosen so the readings sit near its 7.9 V median and stay monotone over the
    workspace.
    """

    radius: float = num(0.0275, "m", 1e-3, 0.2)
    half_angle: float = num(math.radians(8.0), "rad", 0.0, math.pi / 2, lo_open=True)
    prestrain: float = num(0.2, "", 0.0, 1.0)
    r_free: float = num(5000.0, "ohm", 0.0, 1e9, lo_open=True)
    gauge: float = num(1.0, "", 0.0, 10.0)
    supply_v: float = num(24.0, "V", 0.0, 1000.0, lo_open=True)
    r_series: float = num(10000.0, "ohm", 0.0, 1e9, lo_open=True)
    noise_v: float = num(0.005, "V", 0.0, 1.0)


@dataclass
class ModelOptions:
    """Edits that effects make to the model before it is compiled (the ``edit_model`` hook).

    extra_segments: non-actuated segments hung below the connector (payload, seed: 1 or 2).
    tip_mass: extra point mass on the last connector (kg). logged_segments: the load a log
    records for the current rows (count of extra segments; None: not recorded), set by the
    simulator before the effects edit the model; only ``payload`` acts on it.
    """

    extra_segments: int = 0
    tip_mass: float = 0.0
    logged_segments: int | None = None

    @classmethod
    def nominal(cls, robot: "RobotSpec") -> "ModelOptions":
        return cls()


@dataclass(frozen=True)
class RobotSpec:
    """One PAUL segment with its pneumatics, sensors and measurement.

    segment: the soft body. connector_length (m) / connector_mass (kg): the rigid junction at the
    segment's end (fittings, beacon), 25 mm and 37 g so that a module is 125 mm and 187 g.
    base_height: height of the base face above the floor in the scene (m). n_links: links per soft
    body. pneumatics: supply, valves, bladders. sensors: stretch cords and readout. t_max_ms:
    longest valve opening of one command (ms), seed 1000 ms. camera_noise_m: standard deviation
    of the camera-tracked tip position, per axis (m). timestep: physics step (s) of dynamic mode.
    """

    segment: SegmentSpec = field(default_factory=SegmentSpec)
    connector_length: float = num(0.025, "m", 1e-3, 1.0)
    connector_mass: float = num(0.037, "kg", 1e-4, 10.0)
    base_height: float = num(0.45, "m", 0.0, 10.0)
    n_links: int = num(6, "", 2, N_LINKS_MAX, integer=True)
    pneumatics: PneumaticSpec = field(default_factory=PneumaticSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    t_max_ms: float = num(1000.0, "ms", 0.0, 1e4, lo_open=True)
    camera_noise_m: float = num(5e-4, "m", 0.0, 0.01)
    timestep: float = num(5e-4, "s", 1e-5, 1e-2)
    name: str = "paul_segment"

    kind = "paul"

    def replace(self, **kw) -> "RobotSpec":
        return dataclasses.replace(self, **kw)

    def bladder_directions(self) -> np.ndarray:
        """Unit vectors (3, 2) from the axis toward each bladder."""
        ang = self.segment.bladder_angle0 + np.arange(3) * 2 * math.pi / 3
        return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def _cylinder_inertia(mass: float, radius: float, length: float) -> list[float]:
    ixx = mass * (3 * radius**2 + length**2) / 12.0
    return [ixx, ixx, mass * radius**2 / 2.0]


def _soft_body(spec, parent, robot: RobotSpec, tag: str, z0: float, vis, surface_sites: bool):
    """Add one soft body below ``parent`` starting at local z0; returns (last body, end z, hinge
    pairs, slide names, sensor site names per sensor and strand)."""
    seg, n = robot.segment, robot.n_links
    h = seg.length / n
    k_b, k_a = seg.EI / h, seg.EA / h
    m_link = seg.mass / n
    body = parent.add_body(name=f"{tag}_start", pos=[0, 0, z0])
    body.mass = m_link / 2
    body.ipos = [0, 0, h / 4]
    body.inertia = _cylinder_inertia(body.mass, seg.radius, h / 2)
    body.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[seg.radius, h / 4, 0],
                  pos=[0, 0, h / 4], rgba=[0.85, 0.85, 0.8, 0.9])
    bodies = [(body, 0.0)]  # (body, local z of its surface sites)
    hinges, slides = [], []
    pos = h / 2
    for li in range(n):
        last = li == n - 1
        ln = h / 2 if last else h
        child = body.add_body(name=f"{tag}_link{li + 1}", pos=[0, 0, pos])
        sl = f"{tag}_ax{li + 1}"
        child.add_joint(name=sl, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1],
                        stiffness=[k_a, 0, 0], damping=seg.axial_damping)
        slides.append(sl)
        order = ("x", "y") if li % 2 == 0 else ("y", "x")
        for ax in order:
            child.add_joint(name=f"{tag}_b{ax}{li + 1}", type=mujoco.mjtJoint.mjJNT_HINGE,
                            axis=[1, 0, 0] if ax == "x" else [0, 1, 0], stiffness=[k_b, 0, 0],
                            damping=seg.damping)
        hinges.append((f"{tag}_bx{li + 1}", f"{tag}_by{li + 1}"))
        mass = m_link / 2 if last else m_link
        child.mass = mass
        child.ipos = [0, 0, ln / 2]
        child.inertia = _cylinder_inertia(mass, seg.radius, ln)
        child.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                       size=[seg.radius, ln / 2, 0], pos=[0, 0, ln / 2],
                       rgba=[0.85, 0.85, 0.8, 0.9])
        # surface sites at link midpoints (each chord then spans one hinge at its middle) and at
        # the body's end face
        bodies.append((child, h / 2))
        body, pos = child, ln
    sites = []
    if surface_sites:
        sen = robot.sensors
        for si, d in enumerate(robot.bladder_directions()):
            phi = math.atan2(d[1], d[0])
            strands = []
            for sgn in (+1, -1):
                a = phi + sgn * sen.half_angle
                names = []
                for bi, (b, z) in enumerate(bodies):
                    nm = f"s{si + 1}{'ab'[sgn < 0]}{bi}"
                    b.add_site(name=nm, pos=[sen.radius * math.cos(a), sen.radius * math.sin(a), z],
                               size=[0.0015, 0, 0], rgba=[0.1, 0.1, 0.1, 1], group=3)
                    names.append(nm)
                strands.append(names)
            sites.append(strands)
    return body, pos, hinges, slides, sites


def build_spec(robot: RobotSpec, opts: ModelOptions | None = None, *,
               exported: bool = False, scene: bool = True) -> mujoco.MjSpec:
    """Build the robot as an MjSpec, with the effects' edits in ``opts``.

    exported: keep the 0..supply control range for the viewer; the package leaves controls
    unlimited (its pressures come from the valve model and are bounded by the supply anyway).
    scene: add a light, a floor (no contacts) and the "side" camera, as scene.xml does.
    """
    opts = opts or ModelOptions.nominal(robot)
    spec, vis = new_spec(robot.name, robot.timestep)

    if scene:
        add_scene(spec)
    # robot z (segment axis) along world -z: PAUL hangs from its base
    base = spec.worldbody.add_body(name="base", pos=[0, 0, robot.base_height], quat=[0, 1, 0, 0])
    base.add_site(name="base_frame", size=[0.003, 0.003, 0.003], type=mujoco.mjtGeom.mjGEOM_BOX,
                  rgba=[0.2, 0.2, 0.9, 1])
    base.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[robot.segment.radius * 1.3, 0.005, 0], pos=[0, 0, -0.005],
                  rgba=[0.4, 0.4, 0.4, 1])

    parent, z0 = base, 0.0
    hinge_sets, slide_sets, sensor_sites = [], [], None
    for k in range(1 + int(opts.extra_segments)):
        tag = "seg" if k == 0 else f"extra{k}"
        body, pos, hinges, slides, sites = _soft_body(spec, parent, robot, tag, z0, vis, k == 0)
        hinge_sets.append(hinges)
        slide_sets.append(slides)
        if k == 0:
            sensor_sites = sites
        conn = body.add_body(name=f"{tag}_connector", pos=[0, 0, pos])
        last = k == int(opts.extra_segments)
        conn.mass = robot.connector_mass + (opts.tip_mass if last else 0.0)
        conn.ipos = [0, 0, robot.connector_length / 2]
        conn.inertia = _cylinder_inertia(conn.mass, robot.segment.radius, robot.connector_length)
        conn.add_geom(default=vis, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[robot.segment.radius * 1.05, robot.connector_length / 2, 0],
                      pos=[0, 0, robot.connector_length / 2], rgba=[0.3, 0.3, 0.3, 1])
        conn.add_site(name="tip" if k == 0 else f"{tag}_tip", size=[0.004, 0.004, 0.004],
                      type=mujoco.mjtGeom.mjGEOM_BOX,
                      rgba=[0.1, 0.8, 0.1, 1] if k == 0 else [0.8, 0.1, 0.1, 1])
        parent, z0 = conn, robot.connector_length

    # bladders: fixed tendons over the actuated body's hinges (moment arm) and slides (push)
    seg = robot.segment
    for bi, d in enumerate(robot.bladder_directions()):
        m = seg.bladder_arm * np.array([d[1], -d[0]])  # bends the segment away from the bladder
        ten = spec.add_tendon(name=f"bladder{bi + 1}")
        for (jx, jy), sl in zip(hinge_sets[0], slide_sets[0]):
            if abs(m[0]) > 1e-12:
                ten.wrap_joint(jx, float(m[0]))
            if abs(m[1]) > 1e-12:
                ten.wrap_joint(jy, float(m[1]))
            ten.wrap_joint(sl, 1.0)
        act = spec.add_actuator(name=f"p{bi + 1}", target=f"bladder{bi + 1}",
                                trntype=mujoco.mjtTrn.mjTRN_TENDON)
        act.gear = [seg.bladder_area * BAR, 0, 0, 0, 0, 0]
        act.gainprm[0] = 1.0
        if exported:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [0.0, robot.pneumatics.supply_bar]
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    # stretch sensors: U-shaped cords on the surface (down one strand, back up the other)
    for si, (down, up) in enumerate(sensor_sites):
        ten = spec.add_tendon(name=f"sensor{si + 1}", width=0.001, rgba=[0.05, 0.05, 0.05, 1])
        for nm in down + up[::-1]:
            ten.wrap_site(nm)

    spec.add_sensor(name="tip_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="tip",
                    reftype=mujoco.mjtObj.mjOBJ_SITE, refname="base_frame")
    for si in range(3):
        spec.add_sensor(name=f"sensor{si + 1}_length", type=mujoco.mjtSensor.mjSENS_TENDONPOS,
                        objtype=mujoco.mjtObj.mjOBJ_TENDON, objname=f"sensor{si + 1}")
    return spec


def add_scene(spec: mujoco.MjSpec) -> None:
    """Light, floor (no contacts) and a camera looking at the hanging robot from its side."""
    w = spec.worldbody
    w.add_light(name="key", pos=[0.1, -0.6, 0.9], dir=[-0.1, 0.6, -0.8])
    w.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.5, 0.5, 0.01],
               pos=[0, 0, 0], rgba=[0.85, 0.85, 0.85, 1], contype=0, conaffinity=0)
    w.add_camera(name="side", pos=[0.0, -0.75, 0.3], xyaxes=[1, 0, 0, 0, 0, 1])


def build_model(robot: RobotSpec, opts: ModelOptions | None = None) -> mujoco.MjModel:
    return build_spec(robot, opts).compile()
