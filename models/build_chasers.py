"""(Re)build the bundled 3D chasers: models/ur5_chaser.urdf, panda_chaser.urdf, xarm7_chaser.urdf,
ur10_chaser.urdf, z1_chaser.urdf.

Run from anywhere:  python models/build_chasers.py [NAME ...]   (default: every chaser)

Each chaser is a 1 m cubic satellite (uniform-box inertia) carrying a stock arm from
example-robot-data on the centre of its +x face, the arm base's z-axis along the satellite's
+x so that the arm works in front of the satellite. The satellite mass is chosen so that the
arm/satellite mass ratio is close to TARGET_RATIO (the paper's planar system has 6 kg on
60 kg, i.e. 0.1), rounded to MASS_STEP kg, so that arm motion turns the satellite noticeably.
The numbers printed here are the ones documented in models/README.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffplan.robot import ChaserModel, load_chaser
from ffplan.robot.compose import SatelliteBody, arm_urdf, box_inertia, compose_chaser, urdf_mass

HERE = Path(__file__).resolve().parent
TARGET_RATIO = 0.125  # arm mass / satellite mass
MASS_STEP = 5.0  # kg
BOX = (1.0, 1.0, 1.0)  # satellite box edges (m)
MOUNT_XYZ = (BOX[0] / 2.0, 0.0, 0.0)  # centre of the +x face (m)
MOUNT_RPY = (0.0, math.pi / 2.0, 0.0)  # arm base z-axis along satellite +x (rad)

#: bundled name -> (arm, end-effector frame, expected arm DoF, a typical arm configuration)
CHASERS = {
    "ur5_chaser": ("ur5", "tool0", 6, (0.0, -1.57, 1.57, 0.0, 0.0, 0.0)),
    "panda_chaser": ("panda", "panda_hand_tcp", 7, (0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.0)),
    "xarm7_chaser": ("xarm7", "link_eef", 7, (0.0, 0.0, 0.0, 1.57, 0.0, 1.57, 0.0)),
    "ur10_chaser": ("ur10", "tool0", 6, (0.0, -1.57, 1.57, 0.0, 0.0, 0.0)),
    "z1_chaser": ("z1", "gripperStator", 6, (0.0, 1.57, -1.57, 0.0, 0.0, 0.0)),
}


def satellite_for(arm_mass: float) -> SatelliteBody:
    mass = MASS_STEP * round(arm_mass / TARGET_RATIO / MASS_STEP)
    return SatelliteBody(mass=mass, size=BOX, inertia=box_inertia(mass, BOX))


def satellite_turn(chaser: ChaserModel, theta: tuple[float, ...]) -> np.ndarray:
    """Satellite rotation rate per unit joint rate (rad/rad) at zero momentum, per joint."""
    model = chaser.model
    mass = pin.crba(model, model.createData(), chaser.neutral_q(np.array(theta)))
    mass = np.triu(mass) + np.triu(mass, 1).T
    base_twist = -np.linalg.solve(mass[:6, :6], mass[:6, 6:])
    return np.linalg.norm(base_twist[3:], axis=0)


def main(names: list[str]) -> None:
    unknown = set(names) - set(CHASERS)
    if unknown:
        raise SystemExit(f"unknown chasers {sorted(unknown)}; known: {', '.join(CHASERS)}")
    for bundled, (arm, frame, dof, theta) in CHASERS.items():
        if names and bundled not in names:
            continue
        arm_mass = urdf_mass(arm_urdf(arm))
        body = satellite_for(arm_mass)
        path = compose_chaser(
            arm,
            HERE / f"{bundled}.urdf",
            satellite=body,
            mount_xyz=MOUNT_XYZ,
            mount_rpy=MOUNT_RPY,
            name=bundled,
        )
        chaser = load_chaser(bundled, load_visuals=False)
        if chaser.n_joints != dof or chaser.end_effector_frame != frame:
            raise SystemExit(f"{bundled}: {chaser.n_joints} joints, expected {dof} and {frame}")
        if abs(chaser.total_mass - body.mass - arm_mass) > 1e-9:
            raise SystemExit(f"{bundled}: total mass {chaser.total_mass} kg is inconsistent")
        moments = ", ".join(f"{i:.4f}" for i in body.inertia_diagonal)
        print(f"{bundled}: {path.relative_to(HERE.parent)}")
        print(f"  arm {arm}: {arm_mass:.4f} kg, {chaser.n_joints} joints, end effector {frame}")
        print(f"  satellite: {body.mass:g} kg, box {BOX} m, inertia diag ({moments}) kg m^2")
        ratio = arm_mass / body.mass
        print(f"  arm/satellite mass ratio {ratio:.4f}, system mass {chaser.total_mass:.4f} kg")
        print(f"  mount xyz {MOUNT_XYZ} m, rpy (0, pi/2, 0) rad")
        effort = ", ".join(f"{e:g}" for e in chaser.model.effortLimit[chaser.nv_base:])
        print(f"  effort limits ({effort}) N m")
        turn = ", ".join(f"{t:.3f}" for t in satellite_turn(chaser, theta))
        print(f"  satellite turn per joint at theta={theta}: ({turn}) rad/rad")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
