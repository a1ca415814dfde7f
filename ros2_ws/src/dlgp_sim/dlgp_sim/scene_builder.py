"""From a problem file to a MuJoCo model: table, Panda, ArUco blocks, hook and holder, camera.

World frame = robot base frame (x forward, y left, z up), table surface at z = 0, lengths in m.
Names in the model (used by teleports, wrenches and :mod:`dlgp_sim.scene_index`):

- each block is a free body named as in the problem file, one box geom ``<name>`` textured with its
  marker (:mod:`dlgp_sim.aruco_texture`); a block ``on`` another sits centred on it with its yaw;
- the tool is a free body named ``tool.name`` (:mod:`dlgp_sim.hook`), its holder ``tool_holder``;
- the table is the world geom ``table``; the camera is ``camera``, the second camera
  (:func:`dlgp_interfaces.camera.side_camera`) ``side_camera``; the TCP site is ``tcp``;
- actuators: torque motors ``panda_joint1..7`` (ctrl = torque, N·m, clipped to 87/12) and the
  gripper servo ``gripper`` (:mod:`dlgp_sim.gripper`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from dlgp_description.panda import ARM_JOINTS, TAU_MAX, TCP_FRAME
from dlgp_interfaces.camera import CameraConfig, camera_from_problem, side_camera
from dlgp_interfaces.hook import HookGeometry
from dlgp_interfaces.marker_board import BOARD_THICKNESS, MarkerBoard, default_board
from dlgp_interfaces.markers import MARKER_FRACTION, tool_marker_id
from dlgp_interfaces.problem import Problem, initial_block_pose
from dlgp_interfaces.transforms import yaw_quaternion_wxyz

from dlgp_sim.aruco_texture import block_cube_texture
from dlgp_sim.gripper import GripperConfig, add_gripper
from dlgp_sim.hook import HOLDER_BODY, add_holder, add_hook
from dlgp_sim.panda_model import panda_spec

CAMERA = "camera"
SIDE_CAMERA = "side_camera"
TABLE = "table"
TCP_SITE = "tcp"
TOOL_TEXTURE = "tool_marker"


@dataclass(frozen=True)
class SceneConfig:
    """Physics and appearance parameters of the scene (SI units)."""

    timestep: float = 0.001
    """Physics step (s): 1 kHz."""
    impratio: float = 10.0
    """Frictional-to-normal constraint impedance ratio (elliptic cones): stops slow slip in the grasp."""
    noslip_iterations: int = 5
    """Iterations of MuJoCo's noslip solver after the main one. Without it the soft friction constraints
    creep under a steady load: the hook turned nose-down in the hand at about 6 deg/s (to 24 deg, where
    it met the fingers) whatever the squeeze (25 or 70 N), and a pull's foot came down on the block it
    should have come down behind (Tower-Tool-8 seed 11). With 5 it stays within 0.5 deg; a physics
    step costs about 30 % more (benchmarks.md, gripper table)."""
    block_density: float = 800.0
    """kg/m³: a 5 cm cube weighs 0.1 kg."""
    block_friction: tuple[float, float, float] = (0.6, 0.005, 0.0001)
    table_friction: tuple[float, float, float] = (0.6, 0.005, 0.0001)
    marker_cell: int = 128
    """Texture pixels per block face."""
    marker_fraction: float = MARKER_FRACTION
    """Side of each printed marker as a fraction of its face's shorter side."""
    gripper: GripperConfig = field(default_factory=GripperConfig)
    hook: HookGeometry = field(default_factory=HookGeometry)
    marker_board: bool = False
    """Print the extrinsics board on the table: :func:`dlgp_interfaces.marker_board.default_board` of the
    problem's camera (not of a camera passed in: the board stays where it is when the camera moves)."""


def _add_marker_material(
    spec: mujoco.MjSpec,
    name: str,
    dictionary: str,
    marker_id: int,
    size: float,
    height: float,
    config: SceneConfig,
) -> None:
    data = block_cube_texture(dictionary, marker_id, size, height, config.marker_cell, config.marker_fraction)
    texture = spec.add_texture(
        name=name,
        type=mujoco.mjtTexture.mjTEXTURE_CUBE,
        width=config.marker_cell,
        height=6 * config.marker_cell,
        nchannel=3,
    )
    texture.data = data.tobytes()
    material = spec.add_material(name=name, specular=0.0, shininess=0.0, reflectance=0.0)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name


def _check_names(problem: Problem, spec: mujoco.MjSpec) -> None:
    taken = {body.name for body in spec.bodies} | {TABLE, HOLDER_BODY, CAMERA, SIDE_CAMERA}
    names = list(problem.block_names) + ([problem.tool.name] if problem.tool else [])
    for name in names:
        if name in taken:
            raise ValueError(f"problem {problem.name}: object name {name!r} clashes with a scene name")


def _add_table(spec: mujoco.MjSpec, problem: Problem, config: SceneConfig) -> None:
    x0 = min(-0.3, problem.workspace_x[0] - 0.2)
    x1 = problem.workspace_x[1] + 0.2
    y0, y1 = problem.workspace_y[0] - 0.25, problem.workspace_y[1] + 0.25
    spec.worldbody.add_geom(
        name=TABLE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[(x0 + x1) / 2.0, (y0 + y1) / 2.0, -0.025],
        size=[(x1 - x0) / 2.0, (y1 - y0) / 2.0, 0.025],
        friction=list(config.table_friction),
        rgba=[0.45, 0.38, 0.3, 1.0],
    )


def _add_board(spec: mujoco.MjSpec, board: MarkerBoard, config: SceneConfig) -> None:
    """Each board marker as a thin plate on the table that nothing collides with."""
    plate = board.size / config.marker_fraction
    for marker in board.markers:
        name = f"board_{marker.marker_id}"
        _add_marker_material(spec, name, board.dictionary, marker.marker_id, plate, BOARD_THICKNESS, config)
        spec.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[marker.x, marker.y, board.z - BOARD_THICKNESS / 2.0],
            quat=yaw_quaternion_wxyz(marker.yaw),
            size=[plate / 2.0, plate / 2.0, BOARD_THICKNESS / 2.0],
            contype=0,
            conaffinity=0,
            material=name,
        )


def _add_camera(spec: mujoco.MjSpec, camera: CameraConfig, name: str = CAMERA) -> None:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, camera.camera_axes().ravel())
    spec.worldbody.add_camera(name=name, pos=list(camera.position), quat=list(quat), fovy=camera.fovy_deg)
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, camera.width)
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, camera.height)


def _add_arm_motors(spec: mujoco.MjSpec) -> None:
    for joint, limit in zip(ARM_JOINTS, TAU_MAX, strict=True):
        actuator = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
        actuator.ctrllimited = True
        actuator.ctrlrange = [-limit, limit]


def build_scene_spec(
    problem: Problem, camera: CameraConfig | None = None, config: SceneConfig = SceneConfig()
) -> mujoco.MjSpec:
    """The scene of ``problem`` as an editable :class:`mujoco.MjSpec` (see the module docstring)."""
    spec = panda_spec()
    spec.modelname = f"dlgp_{problem.name}"
    _check_names(problem, spec)
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = config.impratio
    spec.option.noslip_iterations = config.noslip_iterations
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.worldbody.add_light(
        name="sun",
        pos=[0.5, 0.0, 3.0],
        dir=[0.3, 0.2, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.5, 0.5, 0.5],
        specular=[0.0, 0.0, 0.0],
        castshadow=False,
    )
    _add_table(spec, problem, config)
    _add_arm_motors(spec)
    add_gripper(spec, config.gripper)
    spec.body(TCP_FRAME).add_site(name=TCP_SITE, size=[0.005, 0.005, 0.005], rgba=[1.0, 0.0, 0.0, 0.0])
    for block in problem.blocks:
        _add_marker_material(
            spec,
            f"{block.name}_marker",
            problem.marker_dict,
            block.marker_id,
            block.size,
            block.height,
            config,
        )
        pos, yaw = initial_block_pose(problem, block.name)
        body = spec.worldbody.add_body(name=block.name, pos=list(pos), quat=yaw_quaternion_wxyz(yaw))
        body.add_freejoint(name=block.name)
        body.add_geom(
            name=block.name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[block.size / 2.0, block.size / 2.0, block.height / 2.0],
            density=config.block_density,
            friction=list(config.block_friction),
            material=f"{block.name}_marker",
        )
    if problem.tool is not None:
        pad = config.hook.pad
        _add_marker_material(
            spec, TOOL_TEXTURE, problem.marker_dict, tool_marker_id(problem), pad, config.hook.height, config
        )
        add_hook(spec, problem.tool, config.hook, TOOL_TEXTURE)
        add_holder(spec, problem.tool, config.hook)
    view = camera if camera is not None else camera_from_problem(problem)
    if config.marker_board:
        _add_board(spec, default_board(camera_from_problem(problem)), config)
    _add_camera(spec, view)
    _add_camera(spec, side_camera(problem), SIDE_CAMERA)
    return spec


def build_scene(
    problem: Problem, camera: CameraConfig | None = None, config: SceneConfig = SceneConfig()
) -> mujoco.MjModel:
    """The compiled MuJoCo model of ``problem``; ``camera`` defaults to :func:`camera_from_problem`."""
    model: mujoco.MjModel = build_scene_spec(problem, camera, config).compile()
    return model
