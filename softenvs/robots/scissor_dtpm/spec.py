"""Physical parameters of the scissor DTPM (seed 002) and its MJCF, built with mujoco.MjSpec.

The mechanism (seed 002, Fig. 1 and Fig. 4(a)): two identical scissor-like limbs (SLiMs) stand on
the fixed platform A1A2 (|A1A2| = l1); each is a lazy-tongs chain of ``n/2`` crossed link pairs,
every link 2*l0 long and pivoted at its midpoint to its partner. The moving platform B1B2 (length
l1) joins the limbs' top corner joints, the intermediate link C1C2 (length l1) joins two more
corner joints, and a servo at A1 and at A2 turns the limb's first link. All links of either limb
are parallel to one of two directions: d_a at theta2 from +X (the link the A2 servo turns) and
d_b at theta1 from -X (the link the A1 servo turns), so every zigzag half-link of eq. (1)-(2) is
l0 * d_a or l0 * d_b and the platform reaches B = A + (n/2) l0 (d_a + d_b).

MJCF structure (planar, in the base body's x-y plane = the paper's frame {B}; the base body is
turned so that {B} Y is world up and gravity acts along -Y, the deployed manipulator standing up):

* each limb is a kinematic *tree* along its zigzag: first link (hinge at A, the servo's), partner
  link (crossing hinge at the midpoint), next unit's first link (hinge at the partner's top end),
  ...; limb 2's corner joint C2 carries the intermediate link (hinge);
* the remaining joints close the kinematic loops as site-to-site ``connect`` equalities: in each
  limb every unit's free top end to the next unit's free bottom end (n/2 - 1 per limb), the
  platform's ends B1 and B2 to the limbs' tops, the intermediate link's C1 end to limb 1;
* the moving platform translates on two slides of the base (its rotation locked). Why: in the
  lattice eq. (1)-(2) describe, the only joints of the two limbs that stay a constant vector
  apart are corner joints, all on the lines A_i + j l0 (d_a + d_b); links between them (B1B2,
  C1C2, the seed's eight redundant intermediate links) all constrain the limbs' difference by
  the same first-order condition, so pins alone leave an infinitesimal "idle motion" (platform
  tilt, resisted only at second order; the seed adds its redundant links "to reduce idle
  motion", Section III-A). Locking the platform's rotation is the translational constraint the
  seed's mobility analysis states; it makes the closed chain first-order rigid. 28 limb hinges +
  2 slides + 1 C1C2 hinge, 29 independent closure rows (the C1C2 rows are then redundant but
  consistent): 2 DOF;
* servos: MuJoCo position actuators (``ctrl`` = joint angle in rad, eq. (8) maps the env's PWM
  to it): a stiff proportional-derivative loop with a stall-torque limit and the reflected rotor
  inertia (armature) of the geared motor.

Geometry choices the paper leaves open (Fig. 1 is missing from the seed text), see README.md:
C1C2 sits at the corner joint m + 1 = 6 half-links from A (zigzag count m = 5 is a crossing pivot,
and the two limbs' crossing pivots are not a constant vector apart, because limb 1 starts with the
other link family, as the mirrored signs of eq. (1)-(2) say; a rigid C1C2 there would lock the
mechanism). The eight redundant intermediate links of Section III-A are not modelled (they add no
mobility and, being exactly redundant, no statics either in a rigid model).

Effects edit the model at build time (``ModelOptions``): ``compliance`` splits every scissor link
into two rigid halves joined at its midpoint by a flex hinge of stiffness 3 EI / (2 l0) (the
kink of a centre-pinned beam loaded at both ends: two cantilevers of length l0, end deflection
F l0^3 / (3 EI) each); ``clearance`` inserts a play hinge (a dead zone of width ``play_rad``
bounded by joint limits, with dry friction) between each servo horn and its link; ``payload``
sets the mass on the gravity sensor at the platform's midpoint.

Units: SI throughout (m, kg, s, rad, N m); the seed's millimetres, grams and degrees are
converted where they appear.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ...validate import num
from . import kinematics as K


@dataclass(frozen=True)
class RobotSpec:
    """The whole manipulator (defaults: seed 002, masses estimated, see README.md).

    l0: half scissor link length (m), links are 2*l0 = 228 mm. l1: |A1A2| = |B1B2| = |C1C2| (m).
    n: zigzag half-links from A to B (even: n/2 crossed pairs per limb). m: the seed's count from
    A2 to C2; C1C2 is attached at the corner joint m + 1 (see module docstring). link_mass: one
    2*l0 scissor link with its share of pins (kg). platform_mass: the B1B2 link with the gravity
    sensor's fixed part and motion-capture markers (kg). cross_link_mass: C1C2 (kg).
    horn_mass: servo horn (kg, only with ``clearance``, where the horn is its own body).
    servo_kp (N m/rad), servo_kv (N m s/rad): the servo's position loop, stiff enough that the
    droop under the mechanism's own weight stays below 0.2 mrad (about 0.15 mm at the platform).
    servo_torque: stall torque (N m), the actuator's force limit. servo_speed: rated speed (rad/s,
    about 0.2 s per 60 deg): in dynamic mode the set point slews toward the target at this rate. servo_armature: rotor inertia reflected
    through the gear train (kg m^2). joint_damping: viscous damping of every other hinge
    (N m s/rad), dynamic mode only. flex_damping (N m s/rad), flex_armature (kg m^2): the flex
    hinges of ``compliance`` in dynamic mode: the links' material and pin damping (damping ratio
    about 3 of the kink mode at the default EI: the sway of the flexible mechanism then settles
    within about 3 s) and an added rotational inertia that keeps that mode
    near 160 Hz, resolved by the 0.5 ms step (with only the half-links' own 5e-5 kg m^2 it sits
    near 270 Hz and the time-stepped mechanism diverges). Neither changes a static equilibrium,
    so quasi-static and dynamic modes agree at rest. theta_ref: joint angles (rad) of the built
    configuration (qpos0, the env's home pose). timestep: physics step of dynamic mode (s). gravity: m/s^2
    along -Y.
    """

    l0: float = K.L0
    l1: float = K.L1
    n: int = K.N_SEGMENTS
    m: int = K.M_SEGMENTS
    link_mass: float = num(0.025, "kg", 1e-4, 10.0)
    platform_mass: float = num(0.15, "kg", 1e-4, 10.0)
    cross_link_mass: float = num(0.03, "kg", 1e-4, 10.0)
    horn_mass: float = num(0.01, "kg", 1e-5, 10.0)
    servo_kp: float = num(2.0e4, "N m/rad", 0.0, 1e7, lo_open=True)
    servo_kv: float = num(60.0, "N m s/rad", 0.0, 1e5)
    servo_torque: float = num(40.0, "N m", 0.0, 1e4, lo_open=True)
    servo_speed: float = num(5.0, "rad/s", 0.0, 100.0, lo_open=True)
    servo_armature: float = num(0.05, "kg m^2", 0.0, 10.0)
    joint_damping: float = num(0.05, "N m s/rad", 0.0, 100.0)
    flex_damping: float = num(1.0, "N m s/rad", 0.0, 1e3)
    flex_armature: float = num(1.0e-4, "kg m^2", 0.0, 10.0)
    theta_ref: tuple[float, float] = num((math.radians(35.0), math.radians(35.0)), "rad",
                                         -math.pi, math.pi)
    timestep: float = num(5e-4, "s", 1e-5, 1e-2)
    gravity: float = num(9.81, "m/s^2", 0.0, 100.0)
    name: str = "scissor_dtpm"

    kind = "dtpm"

    def __post_init__(self):
        if self.n < 4 or self.n % 2:
            raise ValueError(f"n must be an even number >= 4 of half-links, got {self.n}")
        if not 1 <= self.m + 1 < self.n or (self.m + 1) % 2:
            raise ValueError(f"m + 1 must be an even corner-joint count below n, got m={self.m}")
        if min(self.l0, self.l1, self.link_mass, self.platform_mass, self.timestep) <= 0:
            raise ValueError("lengths, masses and the timestep must be positive")

    @property
    def units(self) -> int:
        """Crossed link pairs per limb."""
        return self.n // 2

    @property
    def c_unit(self) -> int:
        """Unit whose partner link's top end carries C (corner joint count m + 1 = 2k + 2)."""
        return (self.m + 1) // 2 - 1

    def replace(self, **kw) -> "RobotSpec":
        return dataclasses.replace(self, **kw)


@dataclass
class ModelOptions:
    """Edits the effects make before compiling (the ``edit_model`` hook).

    flex_EI: in-plane bending stiffness of a scissor link (N m^2); None: rigid links.
    play_rad: width of the dead zone between each servo horn and its link (rad); None: no play.
    play_friction: dry friction in the play (N m), the 44 joints' friction reflected to the servo.
    payload_mass: mass on the gravity sensor (kg).
    """

    flex_EI: float | None = None
    play_rad: float | None = None
    play_friction: float = 0.0
    payload_mass: float = 0.0

    @classmethod
    def nominal(cls, robot: RobotSpec) -> "ModelOptions":
        return cls()


def _dirs(theta1: float, theta2: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors of the two link families: d_a (theta2 from +X), d_b (theta1 from -X)."""
    return (np.array([math.cos(theta2), math.sin(theta2)]),
            np.array([-math.cos(theta1), math.sin(theta1)]))


def _v3(p) -> list[float]:
    return [float(p[0]), float(p[1]), 0.0]


CROSS_RANGE = (math.radians(20.0), math.radians(178.0))
"""Mechanical range of a crossed pair's opening angle 2 beta (rad); the PWM range spans 50-170 deg."""

LIMB_COLOR = ([0.20, 0.45, 0.80, 1.0], [0.85, 0.45, 0.15, 1.0])


def build_spec(robot: RobotSpec, opts: ModelOptions | None = None, *,
               exported: bool = False, scene: bool = True) -> mujoco.MjSpec:
    """Build the mechanism as an MjSpec with the effects' edits in ``opts``.

    exported: limit the servo controls to the PWM range [5, 65] deg for the viewer (the package
    leaves them unlimited: quantization may round a target a fraction of a count past 65 deg).
    scene: add a light, a floor and the "side" camera, as ``models_xml/scissor_dtpm/scene.xml``.
    """
    opts = opts or ModelOptions.nominal(robot)
    l0, l1 = robot.l0, robot.l1
    flex = opts.flex_EI is not None
    play = opts.play_rad is not None and opts.play_rad > 0
    t1, t2 = robot.theta_ref
    da, db = _dirs(t1, t2)

    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.compiler.degree = False
    spec.option.timestep = robot.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -robot.gravity]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE

    if scene:
        add_scene(spec)
    # {B}: x = X, y = Y (up), z = out of the plane toward the viewer (world -y)
    base = spec.worldbody.add_body(name="base", quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0])
    base.add_site(name="A1", pos=[0, 0, 0], size=[0.008, 0, 0], rgba=[0.1, 0.1, 0.1, 1])
    base.add_site(name="A2", pos=[l1, 0, 0], size=[0.008, 0, 0], rgba=[0.1, 0.1, 0.1, 1])
    base.add_geom(name="fixed_platform", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0, 0],
                  fromto=[0, 0, 0, l1, 0, 0], rgba=[0.3, 0.3, 0.3, 1], contype=0, conaffinity=0,
                  group=1, mass=0, density=0)

    r_link = 0.006
    half_mass = robot.link_mass / 2

    def link_geom(body, frame, p_from, p_to, mass, rgba, name=None):
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r_link, 0, 0],
                      fromto=_v3(p_from - frame) + _v3(p_to - frame), mass=mass, rgba=rgba,
                      contype=0, conaffinity=0)

    def hinge(body, name, axis=(0, 0, 1), ref=0.0, **kw):
        j = body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), ref=ref,
                           damping=robot.joint_damping)
        for k, v in kw.items():
            setattr(j, k, v)
        return j

    closures: list[tuple[str, str]] = []
    tops = {}
    c_sites = {}
    for li in (1, 2):
        A = np.array([0.0, 0.0]) if li == 1 else np.array([l1, 0.0])
        u, v = (db, da) if li == 1 else (da, db)  # root family u, partner family v
        root_angle = t1 if li == 1 else t2
        axis = (0, 0, -1) if li == 1 else (0, 0, 1)  # theta1 grows clockwise, theta2 counter
        rgba = LIMB_COLOR[li - 1]
        step = l0 * (u + v)
        parent, parent_frame = base, np.zeros(2)
        if play:
            horn = base.add_body(name=f"horn{li}", pos=_v3(A))
            hinge(horn, f"servo{li}", axis, root_angle, armature=robot.servo_armature)
            horn.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.004, 0],
                          pos=[0, 0, 0.008], mass=robot.horn_mass, rgba=[0.1, 0.1, 0.1, 1],
                          contype=0, conaffinity=0)
            parent, parent_frame = horn, A
        attach = A
        for k in range(robot.units):
            P = A + l0 * u + k * step
            # first link of the unit (family u), frame at its bottom end
            lo = parent.add_body(name=f"l{li}_u{k}" + ("_lo" if flex else ""),
                                 pos=_v3(attach - parent_frame))
            if k == 0:
                if play:
                    hinge(lo, f"play{li}", axis, 0.0, limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                          range=[-opts.play_rad / 2, opts.play_rad / 2],
                          frictionloss=opts.play_friction, solref_limit=[0.002, 1.0],
                          solimp_limit=[0.9999, 0.9999, 0.001, 0.5, 2.0])
                else:
                    hinge(lo, f"servo{li}", axis, root_angle, armature=robot.servo_armature)
            else:
                hinge(lo, f"l{li}_j{2 * k}")
            frame = attach
            if flex:
                link_geom(lo, frame, attach, P, half_mass, rgba)
                hi = lo.add_body(name=f"l{li}_u{k}_hi", pos=_v3(P - frame))
                hinge(hi, f"l{li}_u{k}_flex")
                link_geom(hi, P, P, P + l0 * u, half_mass, rgba)
                u_top_body, u_top_frame = hi, P
            else:
                link_geom(lo, frame, attach, P + l0 * u, robot.link_mass, rgba)
                u_top_body, u_top_frame = lo, frame
            # partner link (family v), crossing hinge at the midpoint P
            vb = lo.add_body(name=f"l{li}_v{k}" + ("_hi" if flex else ""), pos=_v3(P - frame))
            # the pair's opening 2 beta stops short of the links lying flat on each other (the
            # collapsed branch B = A that the folded end of the range comes close to)
            sgn = 1.0 if li == 2 else -1.0  # qpos = sgn * (2 beta - 2 beta_ref)
            rng2b = (np.array(CROSS_RANGE) - (math.pi - t1 - t2)) * sgn
            hinge(vb, f"l{li}_x{k}", limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                  range=sorted(rng2b.tolist()), solref_limit=[0.002, 1.0],
                  solimp_limit=[0.9999, 0.9999, 0.001, 0.5, 2.0])
            if flex:
                link_geom(vb, P, P, P + l0 * v, half_mass, rgba)
                vlo = vb.add_body(name=f"l{li}_v{k}_lo", pos=[0, 0, 0])
                hinge(vlo, f"l{li}_v{k}_flex")
                link_geom(vlo, P, P, P - l0 * v, half_mass, rgba)
                v_bot_body = vlo
            else:
                link_geom(vb, P, P - l0 * v, P + l0 * v, robot.link_mass, rgba)
                v_bot_body = vb
            # loop closure sites: this unit's free top end (family u), its free bottom end (v)
            u_top_body.add_site(name=f"l{li}_u{k}_top", pos=_v3(P + l0 * u - u_top_frame),
                                size=[0.004, 0, 0])
            v_bot_body.add_site(name=f"l{li}_v{k}_bot", pos=_v3(P - l0 * v - P),
                                size=[0.004, 0, 0])
            if k > 0:
                closures.append((f"l{li}_u{k - 1}_top", f"l{li}_v{k}_bot"))
            top = P + l0 * v
            vb.add_site(name=f"l{li}_v{k}_top", pos=_v3(top - P), size=[0.004, 0, 0])
            if k == robot.c_unit:
                c_sites[li] = (vb, P, top)
            parent, parent_frame, attach = vb, P, top
        tops[li] = (parent, parent_frame, attach)

    # moving platform B1B2: translates (two slides of the base), pinned to both limbs' tops
    _, _, B2 = tops[2]
    _, _, B1 = tops[1]
    ctr = 0.5 * (B1 + B2)
    plat = base.add_body(name="platform", pos=_v3(ctr))
    for ax, vec in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
        plat.add_joint(name=f"platform_{ax}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=vec,
                       damping=robot.joint_damping)
    plat.add_geom(name="platform", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[l1 / 2, 0.012, 0.02], pos=[0.0, 0.0, 0.0], mass=robot.platform_mass,
                  rgba=[0.25, 0.25, 0.25, 1], contype=0, conaffinity=0)
    plat.add_site(name="platform_b1", pos=[-l1 / 2, 0, 0], size=[0.004, 0, 0])
    plat.add_site(name="platform_b2", pos=[l1 / 2, 0, 0], size=[0.004, 0, 0])
    plat.add_site(name="platform_center", pos=[0, 0, 0], size=[0.006, 0, 0],
                  rgba=[0.9, 0.1, 0.1, 1])
    closures.append(("platform_b1", "l1_v%d_top" % (robot.units - 1)))
    closures.append(("platform_b2", "l2_v%d_top" % (robot.units - 1)))
    # the load on the gravity sensor at the platform's middle (mass set by ``payload``)
    load = plat.add_body(name="load", pos=[0, 0.03, 0])
    load.add_site(name="load_sensor", pos=[0, -0.015, 0], size=[0.005, 0, 0])
    if opts.payload_mass > 0:
        load.add_geom(name="load", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.015, 0.03],
                      mass=opts.payload_mass, rgba=[0.7, 0.6, 0.1, 1], contype=0, conaffinity=0)
    # intermediate link C1C2 on limb 2's corner joint C2, closed on limb 1's C1
    cb2, cf2, C2 = c_sites[2]
    clink = cb2.add_body(name="c_link", pos=_v3(C2 - cf2))
    hinge(clink, "c_link_c2")
    clink.add_geom(name="c_link", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.005, 0, 0],
                   fromto=[0, 0, 0, -l1, 0, 0], mass=robot.cross_link_mass,
                   rgba=[0.4, 0.4, 0.4, 1], contype=0, conaffinity=0)
    clink.add_site(name="c_link_c1", pos=[-l1, 0, 0], size=[0.004, 0, 0])
    closures.append(("c_link_c1", f"l1_v{robot.c_unit}_top"))

    for s1, s2 in closures:
        spec.add_equality(name=f"close_{s1}", type=mujoco.mjtEq.mjEQ_CONNECT,
                          objtype=mujoco.mjtObj.mjOBJ_SITE, name1=s1, name2=s2,
                          solref=[0.002, 1.0], solimp=[0.9999, 0.9999, 0.001, 0.5, 2.0])

    if flex:  # flex hinge stiffness: a centre-pinned beam, two cantilevers of length l0
        k_flex = 3.0 * opts.flex_EI / (2.0 * l0)
        for j in spec.joints:
            if j.name.endswith("_flex"):
                j.stiffness = [k_flex, 0.0, 0.0]
                j.damping = [robot.flex_damping, 0.0, 0.0]
                j.armature = robot.flex_armature

    lo_c, hi_c = K.ANGLE_MIN, K.ANGLE_MAX
    for li in (1, 2):
        act = spec.add_actuator(name=f"servo{li}", target=f"servo{li}",
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=robot.servo_kp, kv=robot.servo_kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-robot.servo_torque, robot.servo_torque]
        if exported:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [lo_c, hi_c]
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    spec.add_sensor(name="platform_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="platform_center",
                    reftype=mujoco.mjtObj.mjOBJ_SITE, refname="A1")
    for li in (1, 2):
        spec.add_sensor(name=f"encoder{li}", type=mujoco.mjtSensor.mjSENS_JOINTPOS,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=f"servo{li}")
    spec.add_sensor(name="load_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="load_sensor")
    return spec


def closure_pairs(model: mujoco.MjModel) -> list[tuple[int, int]]:
    """(site1, site2) ids of every connect equality (the loop closures)."""
    out = []
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT and model.eq_objtype[i] == \
                mujoco.mjtObj.mjOBJ_SITE:
            out.append((int(model.eq_obj1id[i]), int(model.eq_obj2id[i])))
    return out


def add_scene(spec: mujoco.MjSpec) -> None:
    """Light, floor and the "side" camera facing the mechanism's plane (the scene.xml content)."""
    w = spec.worldbody
    w.add_light(name="key", pos=[0.1, -2.0, 2.5], dir=[0, 0.6, -0.8])
    w.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.01],
               pos=[0, 0, -0.05], rgba=[0.85, 0.85, 0.85, 1], contype=0, conaffinity=0)
    w.add_camera(name="side", pos=[0.091, -3.2, 0.75], xyaxes=[1, 0, 0, 0, 0, 1])


def build_model(robot: RobotSpec, opts: ModelOptions | None = None) -> mujoco.MjModel:
    return build_spec(robot, opts).compile()


def rigid_qpos(model: mujoco.MjModel, robot: RobotSpec, theta) -> np.ndarray:
    """qpos of the rigid mechanism (no flex, no play, exact closures) at joint angles theta (rad).

    Every body of the planar tree turns about {B} z by an angle set by its link family: family
    d_a by theta2 - theta2_ref, family d_b by -(theta1 - theta1_ref), the platform and C1C2 not at
    all; a hinge's qpos is its child's turn minus its parent's (sign of its axis), plus ref; the
    platform's slides move by the analytic displacement of its midpoint. Used as the static
    solver's predictor: deformation is carried over from the last equilibrium, geometry is exact.
    """
    t1, t2 = float(theta[0]), float(theta[1])
    r1, r2 = robot.theta_ref
    turn = {"a": t2 - r2, "b": -(t1 - r1)}
    phi = np.zeros(model.nbody)
    for b in range(1, model.nbody):
        name = model.body(b).name
        if name.startswith("horn"):
            phi[b] = turn["b" if name == "horn1" else "a"]
        elif name.startswith("l1_") or name.startswith("l2_"):
            limb, uv = name[1], name.split("_")[1][0]
            fam = {("1", "u"): "b", ("1", "v"): "a", ("2", "u"): "a", ("2", "v"): "b"}[(limb, uv)]
            phi[b] = turn[fam]
    q = model.qpos0.copy()
    dc = (K.forward_kinematics(t1, t2, "center", l0=robot.l0, l1=robot.l1, n=robot.n)
          - K.forward_kinematics(r1, r2, "center", l0=robot.l0, l1=robot.l1, n=robot.n))
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        name = model.joint(j).name
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            q[adr] += dc[0] if name.endswith("_x") else dc[1]
            continue
        b = model.jnt_bodyid[j]
        rel = phi[b] - phi[model.body_parentid[b]]
        q[adr] += rel * float(np.sign(model.jnt_axis[j, 2]))
    return q
