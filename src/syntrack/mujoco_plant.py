"""A MuJoCo physics-engine plant: the robot as rigid bodies with wheel-ground contact.

The model is generated from the robot parameters: a chassis (free joint, mass m_c, yaw inertia
I_c, centre of mass d ahead of the axle midpoint A at axle height), two driven wheels (hinges
at +-l, mass m_w, inertia I_w about the axle and I_m about a diameter; each touches the ground
at one point, through a sphere of the wheel's radius, so that a wheel's contact patch does not
scrub against the turn as a cylinder's two rim edges would) and
two ball casters, front and rear at +-caster_distance_m, with their own low friction and a
small clearance (the front one carries the load the centre of mass puts ahead of the axle;
the rear one only catches a backward pitch). Its total mass is m and its yaw inertia about A is
I of eq. (9), and the wheel friction b, c is each hinge's damping and frictionloss, so on flat
ground with rolling wheels it reduces to the dynamic model. (MuJoCo
combines two geoms' friction by the larger one: the floor carries the casters' low friction
and the wheels their own, so wheel contacts get the wheels' and caster contacts the casters'.)

syntrack steps it at the control rate, with `substeps` physics steps per control step, from
the episode driver of every plant stepped from Python (episode.py), which runs the same
controller-side kernel as the compiled plants (closed_loop.control_period): slips, controllers,
sensing, actuation, metrics, logs and divergence bookkeeping are the same code; this module
supplies only the state read, the input write and the step. The torque noise acts as
a force -d1 along the heading at the centre of mass and a torque -d2 about the vertical; a slip
jumps the free joint. A tip-over (chassis more than 45 degrees from upright) or a driven wheel
off the ground for over 0.2 s ends the run as diverged. So does any warning MuJoCo raises in a
physics step (bad qpos, qvel, qacc or ctrl, a singular mass matrix, a full contact or constraint
buffer): autoreset is disabled, since MuJoCo would otherwise put the robot back at the model's
origin and the run would go on from there as if nothing had happened.
Needs `pip install syntrack[mujoco]`.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from syntrack.constraints import NON_NEGATIVE, POSITIVE, Number, check_fields, ruled
from syntrack.divergence import DivergenceCause
from syntrack.errors import UserError
from syntrack.models import PLANT_MUJOCO
from syntrack.robot import RobotParams

CASTER_RADIUS_M = 0.03
WHEEL_HALF_WIDTH_M = 0.02
TIP_OVER_COS = math.cos(math.radians(45.0))
LOST_CONTACT_S = 0.2
CAUSE_NON_FINITE_STATE = int(DivergenceCause.NON_FINITE_STATE)
CAUSE_TIPPED = int(DivergenceCause.TIPPED_OVER)
CAUSE_LOST_CONTACT = int(DivergenceCause.LOST_CONTACT)
# MuJoCo's warnings, in the order one physics step can raise them (checkPos, checkVel, forward,
# checkAcc): warning MUJOCO_WARNINGS[j] is divergence cause CAUSE_MUJOCO_WARNING + j, and one this
# list does not name (a later MuJoCo's) is CAUSE_MUJOCO_WARNING + len(MUJOCO_WARNINGS).
MUJOCO_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADCTRL", "mjWARN_INERTIA",
                   "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL", "mjWARN_BADQACC")
CAUSE_MUJOCO_WARNING = int(DivergenceCause.MUJOCO_BAD_QPOS)
assert (CAUSE_MUJOCO_WARNING + len(MUJOCO_WARNINGS)
        == int(DivergenceCause.MUJOCO_UNKNOWN_WARNING))


def _mujoco():
    try:
        import mujoco
    except ImportError:
        mujoco = None
    if not hasattr(mujoco, "MjModel"):  # None, or a folder named mujoco found on sys.path
        raise UserError('plant: "mujoco" needs the MuJoCo package: pip install '
                        '"syntrack[mujoco]"')
    return mujoco


@dataclass(frozen=True)
class MuJoCoPlant:
    """The robot in MuJoCo; contact and stepping settings as in the scenario's [mujoco]."""

    robot: RobotParams = field(default_factory=RobotParams)
    substeps: int = ruled(5, Number(ge=1, le=100, integer=True))  # physics steps per control step
    # sliding friction coefficient
    wheel_friction: float = ruled(1.0, POSITIVE.within(1e-4, 100, "(friction coefficient)"))
    caster_friction: float = ruled(0.01, NON_NEGATIVE.within(0, 100, "(friction coefficient)"))
    # front and rear, from the axle midpoint
    caster_distance_m: float = ruled(0.25, POSITIVE.within(1e-4, 100, "m"))
    # gap under the casters at rest
    caster_clearance_m: float = ruled(0.001, NON_NEGATIVE.within(0, 1, "m"))
    kind: int = field(default=PLANT_MUJOCO, init=False, repr=False)

    def __post_init__(self):
        check_fields(self, "mujoco")
        if self.caster_friction > self.wheel_friction:
            raise UserError(f"mujoco.caster_friction: {self.caster_friction} above the wheels' "
                            f"{self.wheel_friction} (MuJoCo takes the larger friction of two "
                            "geoms, and the floor carries the casters')")
        if self.caster_distance_m <= self.robot.com_offset_m:
            raise UserError(f"mujoco.caster_distance_m: {self.caster_distance_m} m must be "
                            f"beyond the centre of mass ({self.robot.com_offset_m} m ahead)")

    def pack(self) -> np.ndarray:
        return self.robot.pack()

    @contextmanager
    def start_episode(self, dt_s: float, initial_state):
        """One robot's episode (the plant seam of episode.py), MuJoCo's warnings silenced."""
        mujoco = _mujoco()
        with _quiet_warnings(mujoco):
            yield _Episode(mujoco, self, dt_s, initial_state)

    def mjcf(self, dt_s: float) -> str:
        """The MJCF model text for a control step of dt_s."""
        r = self.robot
        R, l, d = r.wheel_radius_m, r.half_track_m, r.com_offset_m
        ic = r.chassis_inertia_kgm2
        z_caster = -R + CASTER_RADIUS_M + self.caster_clearance_m
        mu_w, mu_c = self.wheel_friction, self.caster_friction
        # One rigid wheel has I_axle <= 2 I_diameter; the paper's I_w = 0.0025 exceeds
        # 2 I_m = 0.0024: the excess is motor-rotor inertia reflected through the gearbox,
        # which turns with the wheel only, as a joint armature.
        i_m = r.wheel_diameter_inertia_kgm2
        i_axle = min(r.wheel_inertia_kgm2, 1.999 * i_m)
        armature = r.wheel_inertia_kgm2 - i_axle
        # Wheel friction on each hinge, as the dynamic plant's: MuJoCo's joint damping is the
        # passive torque -b qvel, its frictionloss a dry friction of at most c opposing qvel
        # (a constraint: c sign(phi') while turning, up to c holding it at rest). Written only
        # where nonzero, so that a frictionless robot's model text is what it always was.
        hinge = "".join(f' {name}="{value!r}"' for name, value in
                        (("damping", r.viscous_Nm_s_rad), ("frictionloss", r.coulomb_Nm))
                        if value)
        wheel = (f'<inertial pos="0 0 0" mass="{r.wheel_mass_kg!r}" diaginertia='
                 f'"{i_m!r} {i_axle!r} {i_m!r}"/>'
                 f'<geom type="sphere" size="{R!r}" friction="{mu_w!r} 0 0" rgba="0 0 0 0"/>'
                 f'<geom type="cylinder" size="{R!r} {WHEEL_HALF_WIDTH_M}" euler="90 0 0" '
                 f'contype="0" conaffinity="0" mass="0" rgba="0.1 0.1 0.1 1"/>')
        casters = "".join(
            f'<geom name="{name}_caster" type="sphere" size="{CASTER_RADIUS_M}" '
            f'pos="{sign * self.caster_distance_m!r} 0 {z_caster!r}" condim="3" '
            f'friction="{mu_c!r} 0 0" rgba="0.6 0.6 0.6 1"/>'
            for name, sign in (("front", 1.0), ("rear", -1.0)))
        return f"""<mujoco model="syntrack-robot">
  <option timestep="{dt_s / self.substeps!r}" gravity="0 0 -9.81" integrator="implicitfast">
    <flag autoreset="disable"/>
  </option>
  <default><geom solref="0.01 1" solimp="0.95 0.99 0.001"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" friction="{mu_c!r} 0 0"/>
    <body name="chassis" pos="0 0 {R!r}">
      <freejoint name="base"/>
      <inertial pos="{d!r} 0 0" mass="{r.chassis_mass_kg!r}" diaginertia="{ic!r} {ic!r} {ic!r}"/>
      <geom name="deck" type="box" size="0.2 0.12 0.01" pos="0 0 0.05" contype="0"
            conaffinity="0" mass="0" rgba="0.8 0.2 0.1 1"/>
      {casters}
      <body name="wheel_right" pos="0 {-l!r} 0"><joint name="right" type="hinge" axis="0 1 0"
        armature="{armature!r}"{hinge}/>
        {wheel}</body>
      <body name="wheel_left" pos="0 {l!r} 0"><joint name="left" type="hinge" axis="0 1 0"
        armature="{armature!r}"{hinge}/>
        {wheel}</body>
    </body>
  </worldbody>
  <actuator><motor name="right" joint="right"/><motor name="left" joint="left"/></actuator>
</mujoco>"""

    def build(self, dt_s: float, initial_state) -> tuple:
        """(model, data) at the initial state (x, y, theta, v, omega), wheels rolling.

        Autoreset is off (also when the model text is loaded elsewhere): a bad state stays bad.
        """
        mujoco = _mujoco()
        model = mujoco.MjModel.from_xml_string(self.mjcf(dt_s))
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        data = mujoco.MjData(model)
        x, y, theta, v, omega = (float(c) for c in initial_state)
        data.qpos[0:3] = (x, y, self.robot.wheel_radius_m)
        data.qpos[3:7] = (math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))
        data.qvel[0:3] = (v * math.cos(theta), v * math.sin(theta), 0.0)
        data.qvel[3:6] = (0.0, 0.0, omega)  # body frame = world frame about z when upright
        R, l = self.robot.wheel_radius_m, self.robot.half_track_m
        data.qvel[6] = (v + l * omega) / R
        data.qvel[7] = (v - l * omega) / R
        mujoco.mj_forward(model, data)
        return model, data


class _Warnings:
    """Watches MuJoCo's warning counters (data.warning[w].number) for any new warning."""

    def __init__(self, mujoco, data):
        self.numbers = data.warning.number  # a live view of the counters
        self.index = np.array([int(getattr(mujoco.mjtWarning, name)) for name in MUJOCO_WARNINGS])
        self.before = self.numbers.copy()

    def cause(self) -> int:
        """0, or the divergence cause of the first warning raised since the last call."""
        if np.array_equal(self.numbers, self.before):
            return 0
        raised = self.numbers[self.index] > self.before[self.index]
        self.before = self.numbers.copy()
        return CAUSE_MUJOCO_WARNING + (int(np.argmax(raised)) if raised.any()
                                       else len(MUJOCO_WARNINGS))


class _Reader:
    """Reads the unicycle state of the MuJoCo robot (theta kept continuous)."""

    def __init__(self, mujoco, model, data, theta0: float):
        self.mujoco, self.model, self.data = mujoco, model, data
        self.theta = theta0
        self.wheel_bodies = {model.body("wheel_right").id, model.body("wheel_left").id}
        self.floor = model.geom("floor").id
        self.xmat = np.zeros(9)

    def state(self):
        d = self.data
        w, qx, qy, qz = d.qpos[3:7]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        self.theta += math.remainder(yaw - self.theta, 2.0 * math.pi)
        c, s = math.cos(self.theta), math.sin(self.theta)
        v = d.qvel[0] * c + d.qvel[1] * s
        self.mujoco.mju_quat2Mat(self.xmat, d.qpos[3:7])
        # world z of the body angular velocity, summed in this order (a BLAS dot product's
        # order and rounding depend on the CPU)
        m, w_body = self.xmat, d.qvel
        omega = float(m[6] * w_body[3] + m[7] * w_body[4] + m[8] * w_body[5])
        return (float(d.qpos[0]), float(d.qpos[1]), self.theta, float(v), omega,
                float(d.qpos[7]), float(d.qpos[8]), float(d.qvel[6]), float(d.qvel[7]))

    def upright(self) -> bool:
        return self.xmat[8] >= TIP_OVER_COS

    def wheels_on_ground(self) -> bool:
        d, m = self.data, self.model
        touching = set()
        for i in range(d.ncon):
            con = d.contact[i]
            for g, other in ((con.geom1, con.geom2), (con.geom2, con.geom1)):
                if other == self.floor and m.geom_bodyid[g] in self.wheel_bodies:
                    touching.add(m.geom_bodyid[g])
        return len(touching) == 2


@contextmanager
def _quiet_warnings(mujoco):
    """MuJoCo's warning handler silenced: its default prints each warning and appends it to
    MUJOCO_LOG.TXT in the working directory; here a warning ends the run with its cause."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


class _Episode:
    """One robot's episode in MuJoCo (episode.PlantEpisode): the state read, the input write
    and the step; a tip-over, a lost wheel contact or a MuJoCo warning ends it."""

    def __init__(self, mujoco, plant: MuJoCoPlant, dt_s: float, initial_state):
        self.mujoco = mujoco
        self.model, self.data = plant.build(dt_s, initial_state)
        self.reader = _Reader(mujoco, self.model, self.data, float(initial_state[2]))
        self.chassis = self.model.body("chassis").id
        self.warned = _Warnings(mujoco, self.data)  # a warning in mj_forward shows at the next step
        self.substeps = plant.substeps
        self.lost_limit = max(1, round(LOST_CONTACT_S / dt_s))
        self.off_ground = 0
        self.state = self.reader.state()

    def jump(self, dx_m: float, dy_m: float) -> None:
        self.data.qpos[0] += dx_m
        self.data.qpos[1] += dy_m
        self.mujoco.mj_forward(self.model, self.data)
        self.state = self.reader.state()

    def apply(self, tau_right_Nm: float, tau_left_Nm: float, d1_N: float, d2_Nm: float) -> None:
        self.data.ctrl[:] = (tau_right_Nm, tau_left_Nm)
        theta = self.state[2]
        c, s = math.cos(theta), math.sin(theta)
        self.data.xfrc_applied[self.chassis] = (-d1_N * c, -d1_N * s, 0.0, 0.0, 0.0, -d2_Nm)

    def step(self) -> int:
        touched, code = False, 0
        for _ in range(self.substeps):
            self.mujoco.mj_step(self.model, self.data)
            code = self.warned.cause()
            if code:
                break
            touched = touched or self.reader.wheels_on_ground()
        self.off_ground = 0 if touched else self.off_ground + 1
        self.state = self.reader.state()  # the next step's, and the orientation upright() reads
        state_ok = all(math.isfinite(c) for c in self.state)
        return (code or (CAUSE_NON_FINITE_STATE if not state_ok
                         else CAUSE_TIPPED if not self.reader.upright()
                         else CAUSE_LOST_CONTACT if self.off_ground >= self.lost_limit else 0))
