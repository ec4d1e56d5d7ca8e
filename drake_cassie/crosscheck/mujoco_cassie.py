"""Agility Robotics' MuJoCo Cassie beside the project's Drake Cassie.

The MJCF (MuJoCo menagerie ``agility_cassie/cassie.xml``) is read from the
path given, edited in memory with ElementTree and compiled with
``mujoco.MjModel.from_xml_string``; nothing is written to disk:

* mesh assets, mesh geoms (visual only) and file textures are dropped, so
  the file loads without its ``assets/`` folder;
* a floor plane at z = 0 is added (the file has none): friction 1, condim
  3, ``contype`` 0 and ``conaffinity`` the OR of every robot geom's
  ``contype``, so it meets each robot collision geom (the feet included);
* the time step is set (0.5 ms, as the Drake plant's);
* leg-leg contact: Agility's ``collision-left`` (contype 2, conaffinity 4)
  and ``collision-right`` (contype 4, conaffinity 2) classes make the legs
  collide; ``leg_contact=False`` sets every robot geom's ``conaffinity`` to
  0, so the robot's geoms meet the floor only (they met nothing else of the
  robot anyway).

Names: a Drake joint or body is named as MuJoCo's with hyphens replaced by
underscores (``left-hip-roll`` -> ``left_hip_roll``, see
:mod:`drake_cassie.names`); the free joint's body (``cassie-pelvis``) is
Drake's floating base (``pelvis``). MuJoCo's achilles and plantar rods are
bodies with a ball / hinge joint closed by ``connect`` equalities; the
Drake model replaces them by distance constraints
(:func:`~drake_cassie.robot.write_model.loop_closures`, named as the rods),
so their joints are MuJoCo-only: a MuJoCo -> Drake state drops them, a
Drake -> MuJoCo state solves them so that the loops close.

States: MuJoCo's free joint has qpos [p_WP (3), q_WP (w, x, y, z)] and qvel
[v_WP_W (3), w_WP_P (3)] (the angular velocity expressed in the pelvis
frame); Drake's floating base has q [q_WP (w, x, y, z), p_WP] and v
[w_WP_W, v_WP_W], both expressed in the world frame (read from the plant's
floating-base position and velocity starts). Hinge coordinates are equal
in both (the Drake model's reference angles are MuJoCo's ``ref``):
:func:`check_mapping` verifies that by comparing every body's pose and
spatial velocity at one state.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from drake_cassie import names
from drake_cassie.robot.fall_detection import FallCriteria, pelvis_tilt
from drake_cassie.robot.write_model import loop_closures

MUJOCO_INSTALL_HINT = 'pip install -e ".[crosscheck]"'
TIME_STEP = 0.0005  # s, Agility's MJCF and the Drake plant
FLOOR_FRICTION = 1.0  # -, as the Drake ground (CassieConfig.ground_friction)
FLOOR_GEOM = "crosscheck-floor"
MAPPING_TOLERANCE = 1e-6  # m, largest body-position difference the mapping check accepts
LOOP_CLOSURE_TOLERANCE = 1e-9  # m, rod loops closed this well by set_drake_state


class CrosscheckError(ValueError):
    """A user error of the cross-check (a bad MJCF, joints that do not map): one-line message."""


class MujocoNotInstalled(ImportError):
    """The optional ``mujoco`` package is missing."""


def import_mujoco():
    """The ``mujoco`` module, or MujocoNotInstalled saying how to install it."""
    try:
        import mujoco
    except ImportError as error:
        raise MujocoNotInstalled(f"the cross-check needs MuJoCo, which is not installed: "
                                 f"{MUJOCO_INSTALL_HINT}") from error
    return mujoco


def drake_name(mujoco_name: str) -> str:
    """The Drake name of a MuJoCo joint or body ("left-hip-roll" -> "left_hip_roll")."""
    return mujoco_name.replace("-", "_")


def body_side(name: str) -> str | None:
    """"left" / "right" for a leg body or joint (either simulator's name), else None."""
    side = drake_name(name).partition("_")[0]
    return side if side in names.SIDES else None


# --------------------------------------------------------------------------- MJCF


def read_mjcf(path) -> ET.Element:
    """The root <mujoco> element of an MJCF file; CrosscheckError for anything else."""
    path = Path(path)
    if not path.is_file():
        raise CrosscheckError(f"{path}: no such MJCF file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise CrosscheckError(f"{path} is not an MJCF file (not XML: {error})") from None
    if root.tag != "mujoco":
        raise CrosscheckError(f"{path} is not an MJCF file (its root element is <{root.tag}>, "
                              f"not <mujoco>)")
    return root


def _drop_visuals(root: ET.Element) -> None:
    """Remove mesh assets, file textures and mesh geoms (they need the assets/ folder)."""
    dropped_textures = set()
    for asset in root.iter("asset"):
        for element in list(asset):
            if element.tag == "mesh" or (element.tag in ("texture", "skin", "hfield")
                                         and "file" in element.attrib):
                if element.tag == "texture":
                    dropped_textures.add(element.get("name"))
                asset.remove(element)
        for material in asset.iter("material"):
            if material.get("texture") in dropped_textures:
                del material.attrib["texture"]

    def drop_mesh_geoms(parent):
        for child in list(parent):
            if child.tag == "geom" and (child.get("type") == "mesh"
                                        or (child.get("type") is None and "mesh" in child.attrib)):
                parent.remove(child)
            else:
                drop_mesh_geoms(child)

    for worldbody in root.iter("worldbody"):
        drop_mesh_geoms(worldbody)


def _compile(text: str, path):
    mujoco = import_mujoco()
    try:
        return mujoco.MjModel.from_xml_string(text)
    except ValueError as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise CrosscheckError(f"{path}: MuJoCo cannot load this MJCF: {first}") from None


def edited_mjcf(path, *, leg_contact: bool = True, time_step: float = TIME_STEP,
                floor_friction: float = FLOOR_FRICTION) -> str:
    """The MJCF text at ``path`` as the cross-check loads it (see the module doc)."""
    import_mujoco()  # say how to install it before reading anything
    root = read_mjcf(path)
    _drop_visuals(root)
    option = root.find("option")
    if option is None:
        option = ET.Element("option")
        root.insert(0, option)
    option.set("timestep", repr(float(time_step)))
    worldbody = root.find("worldbody")
    if worldbody is None or worldbody.find("body") is None:
        raise CrosscheckError(f"{path} is not a robot MJCF (no <worldbody> with a <body>)")
    robot_bodies = worldbody.findall("body")
    if not leg_contact:
        for body in robot_bodies:
            for geom in body.iter("geom"):
                geom.set("conaffinity", "0")
    # First pass: which collision types the robot's geoms have.
    model = _compile(ET.tostring(root, encoding="unicode"), path)
    robot_geoms = model.geom_bodyid != 0
    contypes = (int(np.bitwise_or.reduce(model.geom_contype[robot_geoms]))
                if robot_geoms.any() else 0)
    if contypes == 0:
        raise CrosscheckError(f"{path}: the robot has no collision geometry (every contype is 0)")
    floor = ET.Element("geom", {
        "name": FLOOR_GEOM, "type": "plane", "size": "0 0 1", "pos": "0 0 0",
        "friction": f"{floor_friction} 0.005 0.0001", "condim": "3",
        "contype": "0", "conaffinity": str(contypes)})
    worldbody.insert(0, floor)
    return ET.tostring(root, encoding="unicode")


def load_mjcf(path, *, leg_contact: bool = True, time_step: float = TIME_STEP,
              floor_friction: float = FLOOR_FRICTION):
    """``mujoco.MjModel`` of the edited MJCF at ``path`` (see the module doc)."""
    return _compile(edited_mjcf(path, leg_contact=leg_contact, time_step=time_step,
                                floor_friction=floor_friction), path)


def _quaternion_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion [w, x, y, z]."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


# ----------------------------------------------------------------- the mapped model


@dataclasses.dataclass
class Rod:
    """A MuJoCo rod closed by a ``connect`` equality: root joint on body1, tip point on body2."""

    name: str  # Drake name of the rod ("left_achilles_rod")
    equality: int
    joint: int  # the rod body's joint (its anchor is the rod's root)
    tip_body: int
    p_tip: np.ndarray  # m, tip attachment point in tip_body's frame
    length: float  # m, nominal: |anchor on the rod body|


class MujocoCassie:
    """Agility's Cassie in MuJoCo (``model``, ``data``), mapped onto a Drake Cassie plant by name.

    Raises CrosscheckError listing the joints it cannot map (a model that is
    not Cassie), or naming missing motors or floor.
    """

    def __init__(self, model, plant, *, source: str = "MJCF"):
        self._mujoco = mujoco = import_mujoco()
        self.model = model
        self.data = mujoco.MjData(model)
        self.plant = plant
        self.source = source
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._map_joints()
        self._map_bodies()
        self._map_actuators()
        self._map_geometries()
        self._map_rods()
        self.time_step = float(model.opt.timestep)

    # -- names ---------------------------------------------------------------

    def _name(self, kind, index: int) -> str:
        return self._mujoco.mj_id2name(self.model, kind, index) or f"<unnamed {index}>"

    def _map_joints(self) -> None:
        mujoco, m, plant = self._mujoco, self.model, self.plant
        joint_type = mujoco.mjtJoint
        free = [j for j in range(m.njnt) if m.jnt_type[j] == joint_type.mjJNT_FREE]
        if len(free) != 1:
            raise CrosscheckError(f"{self.source}: expected one free joint (Cassie's floating "
                                  f"pelvis), found {len(free)}")
        self._free_qpos = int(m.jnt_qposadr[free[0]])
        self._free_dof = int(m.jnt_dofadr[free[0]])
        self.root_body = int(m.jnt_bodyid[free[0]])
        pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._base_q = pelvis.floating_positions_start()
        self._base_v = self._nq + pelvis.floating_velocities_start_in_v()
        rods = {loop.name for loop in loop_closures()}
        compatible = {int(joint_type.mjJNT_HINGE): "revolute",
                      int(joint_type.mjJNT_SLIDE): "prismatic"}
        q_drake, q_mujoco, v_drake, v_mujoco, mapped = [], [], [], [], set()
        self.mujoco_only_joints: list[int] = []
        unmapped = []
        for j in range(m.njnt):
            if j == free[0]:
                continue
            name = self._name(mujoco.mjtObj.mjOBJ_JOINT, j)
            target = drake_name(name)
            kind = compatible.get(int(m.jnt_type[j]))
            if kind and plant.HasJointNamed(target) and \
                    plant.GetJointByName(target).type_name() == kind:
                joint = plant.GetJointByName(target)
                q_drake.append(joint.position_start())
                v_drake.append(self._nq + joint.velocity_start())
                q_mujoco.append(int(m.jnt_qposadr[j]))
                v_mujoco.append(int(m.jnt_dofadr[j]))
                mapped.add(target)
            elif target in rods:
                self.mujoco_only_joints.append(j)
            else:
                unmapped.append(name)
        from pydrake.multibody.tree import JointIndex
        drake_joints = []
        for i in range(plant.num_joints()):
            joint = plant.get_joint(JointIndex(i))
            if joint.num_positions() > 0 and joint.child_body().index() != pelvis.index():
                drake_joints.append(joint.name())
        missing = [j for j in drake_joints if j not in mapped]
        if unmapped or missing:
            raise CrosscheckError(
                f"{self.source}: cannot map its joints onto the Drake Cassie model: MuJoCo joints "
                f"with no Drake joint: {unmapped}; Drake joints not in the MJCF: {missing}")
        self._q_drake, self._q_mujoco = np.array(q_drake), np.array(q_mujoco)
        self._v_drake, self._v_mujoco = np.array(v_drake), np.array(v_mujoco)

    def _map_bodies(self) -> None:
        m, plant = self.model, self.plant
        self.bodies = []  # (MuJoCo body id, Drake body), every body the two models share
        self._mujoco_body_of = {}
        for b in range(1, m.nbody):
            mujoco_name = self._name(self._mujoco.mjtObj.mjOBJ_BODY, b)
            name = names.PELVIS_BODY if b == self.root_body else drake_name(mujoco_name)
            self._mujoco_body_of[name] = b
            if plant.HasBodyNamed(name):
                self.bodies.append((b, plant.GetBodyByName(name)))

    def _map_actuators(self) -> None:
        mujoco, m = self._mujoco, self.model
        by_joint = {}
        for a in range(m.nu):
            if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
                continue
            joint = int(m.actuator_trnid[a, 0])
            by_joint[drake_name(self._name(mujoco.mjtObj.mjOBJ_JOINT, joint))] = (a, joint)
        missing = [j for j in names.MOTOR_JOINTS if j not in by_joint]
        if missing:
            raise CrosscheckError(f"{self.source}: no MuJoCo joint actuator drives {missing}")
        self._actuators = np.array([by_joint[j][0] for j in names.MOTOR_JOINTS])
        joints = [by_joint[j][1] for j in names.MOTOR_JOINTS]
        self._motor_qpos = np.array([m.jnt_qposadr[j] for j in joints])
        self._motor_dof = np.array([m.jnt_dofadr[j] for j in joints])
        self.gear = m.actuator_gear[self._actuators, 0].copy()
        limited = m.actuator_ctrllimited[self._actuators].astype(bool)
        ctrl_limit = np.where(limited, np.min(np.abs(m.actuator_ctrlrange[self._actuators]),
                                               axis=1), np.inf)
        self.joint_torque_limits = ctrl_limit * np.abs(self.gear)  # N*m, joint side

    def _map_geometries(self) -> None:
        mujoco, m = self._mujoco, self.model
        self.floor_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
        if self.floor_geom < 0:
            raise CrosscheckError(f"{self.source}: the model has no floor '{FLOOR_GEOM}' "
                                  f"(load it with load_mjcf)")
        bodies = m.geom_bodyid
        robot = m.body_rootid[bodies] == self.root_body
        sides = np.array([body_side(self._name(mujoco.mjtObj.mjOBJ_BODY, b)) or "" for b in
                          range(m.nbody)])
        geom_side = sides[bodies]
        # 1 for a left-leg geom, 2 for a right-leg one: a pair is leg-leg when the product is 2.
        self._geom_side = np.where(geom_side == names.SIDES[0], 1,
                                   np.where(geom_side == names.SIDES[1], 2, 0)) * robot
        feet = {self._mujoco_body_of[f] for f in names.FOOT_CONTACT_BODIES}
        self._geom_non_foot = robot & ~np.isin(bodies, list(feet))
        self._geom_body_name = [names.PELVIS_BODY if b == self.root_body else
                                drake_name(self._name(mujoco.mjtObj.mjOBJ_BODY, b))
                                for b in bodies]

    def _map_rods(self) -> None:
        mujoco, m = self._mujoco, self.model
        self.rods: list[Rod] = []
        for e in range(m.neq):
            if m.eq_type[e] != mujoco.mjtEq.mjEQ_CONNECT or \
                    m.eq_objtype[e] != mujoco.mjtObj.mjOBJ_BODY:
                continue
            rod_body, tip_body = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            if m.body_jntnum[rod_body] < 1:
                continue
            self.rods.append(Rod(drake_name(self._name(mujoco.mjtObj.mjOBJ_BODY, rod_body)), e,
                                 int(m.body_jntadr[rod_body]), tip_body,
                                 m.eq_data[e, 3:6].copy(),
                                 float(np.linalg.norm(m.eq_data[e, 0:3]))))
        self._rod_joints = np.array([r.joint for r in self.rods], dtype=int)
        self._rod_tips = np.array([r.tip_body for r in self.rods], dtype=int)
        self._rod_p_tip = np.array([r.p_tip for r in self.rods]).reshape(-1, 3)
        self._rod_lengths = np.array([r.length for r in self.rods])
        self._connect = [(int(m.eq_obj1id[e]), m.eq_data[e, 0:3].copy(),
                          int(m.eq_obj2id[e]), m.eq_data[e, 3:6].copy())
                         for e in range(m.neq)
                         if m.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT
                         and m.eq_objtype[e] == mujoco.mjtObj.mjOBJ_BODY and m.eq_active0[e]]

    # -- states --------------------------------------------------------------

    def drake_state(self) -> np.ndarray:
        """The Drake plant state x = [q; v] of MuJoCo's current qpos, qvel (rod joints dropped)."""
        qpos, qvel = self.data.qpos, self.data.qvel
        x = np.empty(self._nq + self._nv)
        f, fd, bq, bv = self._free_qpos, self._free_dof, self._base_q, self._base_v
        quaternion = qpos[f + 3:f + 7]
        x[bq:bq + 4] = quaternion
        x[bq + 4:bq + 7] = qpos[f:f + 3]
        x[bv:bv + 3] = _quaternion_matrix(quaternion) @ qvel[fd + 3:fd + 6]
        x[bv + 3:bv + 6] = qvel[fd:fd + 3]
        x[self._q_drake] = qpos[self._q_mujoco]
        x[self._v_drake] = qvel[self._v_mujoco]
        return x

    def set_drake_state(self, x) -> float:
        """Set qpos, qvel from a Drake state, the rod joints solved so the loops close.

        Returns the largest loop-closure error left (m); runs ``mj_forward``.
        """
        mujoco, m, d = self._mujoco, self.model, self.data
        x = np.asarray(x, dtype=float)
        if x.shape != (self._nq + self._nv,):
            raise ValueError(f"Drake state: expected {self._nq + self._nv} values, received "
                             f"{x.shape}")
        f, fd, bq, bv = self._free_qpos, self._free_dof, self._base_q, self._base_v
        quaternion = x[bq:bq + 4] / np.linalg.norm(x[bq:bq + 4])
        d.qpos[f:f + 3] = x[bq + 4:bq + 7]
        d.qpos[f + 3:f + 7] = quaternion
        d.qvel[fd:fd + 3] = x[bv + 3:bv + 6]
        d.qvel[fd + 3:fd + 6] = _quaternion_matrix(quaternion).T @ x[bv:bv + 3]
        d.qpos[self._q_mujoco] = x[self._q_drake]
        d.qvel[self._v_mujoco] = x[self._v_drake]
        error = self._close_loops()
        mujoco.mj_forward(m, d)
        return error

    def _loop_errors(self) -> np.ndarray:
        d = self.data
        errors = []
        for body1, anchor1, body2, anchor2 in self._connect:
            p1 = d.xpos[body1] + d.xmat[body1].reshape(3, 3) @ anchor1
            p2 = d.xpos[body2] + d.xmat[body2].reshape(3, 3) @ anchor2
            errors.append(p1 - p2)
        return np.concatenate(errors) if errors else np.zeros(0)

    def _loop_jacobian(self, dofs) -> np.ndarray:
        """d(loop errors)/d(qvel[dofs]) at the current kinematics (mj_kinematics, mj_comPos)."""
        mujoco, m, d = self._mujoco, self.model, self.data
        rows = []
        for body1, anchor1, body2, anchor2 in self._connect:
            jacobians = []
            for body, anchor in ((body1, anchor1), (body2, anchor2)):
                point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ anchor
                jacp = np.zeros((3, m.nv))
                mujoco.mj_jac(m, d, jacp, None, point, body)
                jacobians.append(jacp)
            rows.append(jacobians[0] - jacobians[1])
        return np.vstack(rows)[:, dofs]

    def _close_loops(self, max_iterations: int = 50) -> float:
        """Solve the MuJoCo-only (rod) joints' qpos, then qvel, so the connect loops close.

        Gauss-Newton on the rod dofs with minimum-norm steps (an achilles rod's
        spin about its own axis does not move its anchor and is left alone);
        returns the largest loop error left (m).
        """
        mujoco, m, d = self._mujoco, self.model, self.data
        if not self.mujoco_only_joints or not self._connect:
            mujoco.mj_kinematics(m, d)
            return float(np.max(np.abs(self._loop_errors()), initial=0.0))
        ball = int(mujoco.mjtJoint.mjJNT_BALL)
        rod_dofs = np.concatenate([
            np.arange(m.jnt_dofadr[j], m.jnt_dofadr[j] + (3 if m.jnt_type[j] == ball else 1))
            for j in self.mujoco_only_joints])
        other = np.setdiff1d(np.arange(m.nv), rod_dofs)
        step = np.zeros(m.nv)
        for _ in range(max_iterations):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            errors = self._loop_errors()
            if np.max(np.abs(errors)) < 1e-14:
                break
            step[:] = 0.0
            step[rod_dofs] = -np.linalg.lstsq(self._loop_jacobian(rod_dofs), errors,
                                              rcond=None)[0]
            mujoco.mj_integratePos(m, d.qpos, step, 1.0)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        error = float(np.max(np.abs(self._loop_errors())))
        # Velocities: (J_P1 - J_P2) qvel = 0 per loop, solved for the rod dofs (minimum norm).
        G_rod = self._loop_jacobian(rod_dofs)
        G_other = self._loop_jacobian(other)
        d.qvel[rod_dofs] = np.linalg.lstsq(G_rod, -G_other @ d.qvel[other], rcond=None)[0]
        return error

    def reset(self, x) -> float:
        """Start at Drake state ``x`` (time 0, no control); returns the loop-closure error (m)."""
        self._mujoco.mj_resetData(self.model, self.data)
        return self.set_drake_state(x)

    # -- control -------------------------------------------------------------

    def motor_positions(self) -> np.ndarray:
        return self.data.qpos[self._motor_qpos].copy()

    def joint_pd_torques(self, targets, kp, kd, limits) -> np.ndarray:
        """tau = clip(kp (q_d - q) - kd qdot, +-limits) on the motor joints (N*m, joint side)."""
        q = self.data.qpos[self._motor_qpos]
        v = self.data.qvel[self._motor_dof]
        return np.clip(kp * (targets - q) - kd * v, -limits, limits)

    def apply_joint_torques(self, tau) -> None:
        """Joint-side torques (MOTOR_JOINTS order) through MuJoCo's motors: ctrl = tau / gear."""
        self.data.ctrl[:] = 0.0
        self.data.ctrl[self._actuators] = np.asarray(tau) / self.gear

    def step1(self) -> None:
        """``mj_step1``: kinematics and contacts of the current state (then set ctrl)."""
        self._mujoco.mj_step1(self.model, self.data)

    def step2(self) -> None:
        """``mj_step2``: integrate one time step with the ctrl set."""
        self._mujoco.mj_step2(self.model, self.data)

    # -- contacts, rods, falls (valid after step1 / mj_forward) ---------------

    def _active_contacts(self) -> np.ndarray:
        contact = self.data.contact
        if self.data.ncon == 0:
            return np.zeros((0, 2), dtype=int)
        return np.asarray(contact.geom)[np.asarray(contact.exclude) == 0]

    def leg_contact_pairs(self) -> set[tuple[int, int]]:
        """Geom pairs in contact with one geom on a left-leg body and one on a right-leg body."""
        geoms = self._active_contacts()
        if len(geoms) == 0:
            return set()
        leg = self._geom_side[geoms[:, 0]] * self._geom_side[geoms[:, 1]] == 2
        return {(int(min(a, b)), int(max(a, b))) for a, b in geoms[leg]}

    def non_foot_body_on_floor(self) -> str | None:
        """Drake name of a non-foot robot body touching the floor, or None."""
        for a, b in self._active_contacts():
            for g, other in ((a, b), (b, a)):
                if other == self.floor_geom and self._geom_non_foot[g]:
                    return self._geom_body_name[g]
        return None

    def feet_on_floor(self) -> int:
        """Number of floor contacts of the foot bodies' geoms."""
        count = 0
        for a, b in self._active_contacts():
            for g, other in ((a, b), (b, a)):
                if other == self.floor_geom and self.model.body_rootid[
                        self.model.geom_bodyid[g]] == self.root_body and not self._geom_non_foot[g]:
                    count += 1
        return count

    def rod_stretch(self) -> np.ndarray:
        """Per rod (``rods`` order): |tip point - root joint anchor| - nominal length (m)."""
        d = self.data
        if len(self.rods) == 0:
            return np.zeros(0)
        R = d.xmat[self._rod_tips].reshape(-1, 3, 3)
        tips = d.xpos[self._rod_tips] + np.einsum("nij,nj->ni", R, self._rod_p_tip)
        return np.linalg.norm(tips - d.xanchor[self._rod_joints], axis=1) - self._rod_lengths

    def pelvis_height(self) -> float:
        return float(self.data.xpos[self.root_body][2])

    def fall_reason(self, criteria: FallCriteria | None = None) -> str | None:
        """Why Cassie is down by :mod:`~drake_cassie.robot.fall_detection`'s criteria, or None."""
        criteria = criteria or FallCriteria()
        z = self.pelvis_height()
        if not np.isfinite(z):
            return "non-finite pelvis state"
        if z < criteria.min_pelvis_height:
            return f"pelvis height {z:.3f} m below {criteria.min_pelvis_height} m"
        tilt = pelvis_tilt(self.data.xmat[self.root_body].reshape(3, 3))
        if tilt > criteria.max_tilt:
            return f"pelvis tilt {np.degrees(tilt):.1f} deg above " \
                   f"{np.degrees(criteria.max_tilt):.1f} deg"
        body = self.non_foot_body_on_floor()
        if body is not None:
            return f"{body} touched the ground"
        return None


# ------------------------------------------------------------------ mapping check


@dataclasses.dataclass
class MappingCheck:
    """Both models at one joint state: the largest differences found.

    Attributes:
      bodies: number of bodies compared (every body both models have).
      position: max |p_WB (MuJoCo) - p_WB (Drake)| over them (m).
      orientation: max angle between their body frames (rad).
      velocity: max |V_WB_W| difference (spatial velocity at the body origin,
        world frame; rad/s and m/s) at a test velocity.
      loop_closure: max rod-loop error left in MuJoCo (m).
      state_round_trip: max |x - x'| of Drake -> MuJoCo -> Drake states.
      observation: max |o - o'| of the policy observations from x and x'.
      observation_size: number of observation values compared.
      motor_limits: max |joint-side torque limit, MuJoCo (ctrlrange x gear) -
        Drake (effort limit)| (N*m).
    """

    bodies: int
    position: float
    orientation: float
    velocity: float
    loop_closure: float
    state_round_trip: float
    observation: float
    observation_size: int
    motor_limits: float

    @property
    def passed(self) -> bool:
        return self.position <= MAPPING_TOLERANCE

    def lines(self) -> list[str]:
        verdict = "ok" if self.passed else "FAILED"
        return [
            f"  body positions: {self.bodies} bodies in both models, max |p_MuJoCo - p_Drake| = "
            f"{self.position:.2e} m (<= {MAPPING_TOLERANCE:.0e} m: {verdict})",
            f"  body orientations: max angle {self.orientation:.2e} rad",
            f"  body spatial velocities at a test velocity: max difference {self.velocity:.2e}",
            f"  rod loops closed in MuJoCo to {self.loop_closure:.2e} m",
            f"  Drake -> MuJoCo -> Drake state: max difference {self.state_round_trip:.2e}",
            f"  policy observation ({self.observation_size} values) from the MuJoCo-mapped "
            f"state vs Drake's: max difference {self.observation:.2e}",
            f"  motor joint-side torque limits (MuJoCo ctrlrange x gear vs Drake effort "
            f"limits): max difference {self.motor_limits:.2e} N*m",
        ]


def motor_effort_limits(plant) -> np.ndarray:
    """Joint-side effort limits (N*m) of the Drake actuators, MOTOR_JOINTS order."""
    return np.array([plant.GetJointActuatorByName(a).effort_limit() for a in names.ACTUATORS])


def policy_observation(plant, x, command, spec=None, time: float = 0.0) -> np.ndarray:
    """The first-tick observation of the policy ``spec`` (default layout if None) at state x.

    Built by :mod:`drake_cassie.policy.observation` as ``WalkingPolicy``'s
    first tick does: history padded with [s_0, nominal], heading error 0.
    """
    from drake_cassie.policy.observation import (ObservationConfig, StateFeatureExtractor,
                                                 flat_observation, gait_clock, initial_history,
                                                 nominal_motor_positions)
    layout = spec.observation if spec is not None else ObservationConfig()
    nominal = (np.asarray(spec.nominal_motor_positions) if spec is not None
               else nominal_motor_positions(plant))
    features = StateFeatureExtractor(plant)
    state = features(x)
    history = initial_history(state, nominal, max(layout.buffer_length, 1))
    integral = None if layout.tracking_integrals is None else np.zeros(2)
    heading_error = np.array([features.yaw(x) - features.yaw(x)])
    return flat_observation(np.asarray(command, dtype=float), heading_error,
                            gait_clock(time, layout.gait_period), state, history,
                            layout.history_length, integral)


def check_mapping(cassie: MujocoCassie, positions, *, spec=None, command=(0.0, 0.0, 0.9, 0.0),
                  seed: int = 0) -> MappingCheck:
    """Compare the two models at Drake positions ``positions`` mapped into MuJoCo.

    Poses of every shared body at zero velocity; spatial velocities and the
    policy observation at a seeded test velocity (0.3 rad/s or m/s per
    coordinate, normal). Leaves MuJoCo at that state.
    """
    mujoco, m, d, plant = cassie._mujoco, cassie.model, cassie.data, cassie.plant
    context = plant.CreateDefaultContext()
    nv = plant.num_velocities()
    velocities = 0.3 * np.random.default_rng(seed).standard_normal(nv)
    position = orientation = velocity = 0.0
    for v in (np.zeros(nv), velocities):
        x = np.concatenate([np.asarray(positions, dtype=float), v])
        plant.SetPositionsAndVelocities(context, x)
        loop_closure = cassie.set_drake_state(x)
        spatial = np.zeros(6)
        for b, body in cassie.bodies:
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            if not v.any():
                position = max(position, float(np.linalg.norm(
                    d.xpos[b] - X_WB.translation())))
                R = d.xmat[b].reshape(3, 3).T @ X_WB.rotation().matrix()
                orientation = max(orientation, float(np.arccos(np.clip(
                    0.5 * (np.trace(R) - 1.0), -1.0, 1.0))))
            else:
                V_WB = plant.EvalBodySpatialVelocityInWorld(context, body)
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, spatial, 0)
                velocity = max(velocity, float(np.max(np.abs(
                    spatial - np.concatenate([V_WB.rotational(), V_WB.translational()])))))
    x_back = cassie.drake_state()
    round_trip = float(np.max(np.abs(x_back - x)))
    observation = policy_observation(plant, x, command, spec)
    observation_back = policy_observation(plant, x_back, command, spec)
    limits = float(np.max(np.abs(cassie.joint_torque_limits - motor_effort_limits(plant))))
    return MappingCheck(len(cassie.bodies), position, orientation, velocity, loop_closure,
                        round_trip, float(np.max(np.abs(observation - observation_back))),
                        int(observation.size), limits)
