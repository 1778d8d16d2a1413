"""Every link's transform from its parent's, for a joint state: what ``/tf`` carries (no ROS).

Forward kinematics with pinocchio on the installed URDF, as robot_state_publisher does it: for
each URDF joint the pose of its child link in its parent link's frame (a fixed joint's never
changes: ``/tf_static``, :meth:`RobotFrames.static_transforms`; the others' ``/tf``),

    ^parent T_child(q) = (^base T_parent(q))^-1  ^base T_child(q),

with ``^base T_link`` from ``framesForwardKinematics`` (every URDF link is a pinocchio body
frame). Joints not in the joint state keep their neutral position (0).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

__all__ = ["LinkTransform", "RobotFrames"]


@dataclass(frozen=True)
class LinkTransform:
    parent: str
    child: str
    translation: np.ndarray  # (3,) [m], the child's origin in the parent's frame
    quaternion_xyzw: np.ndarray  # (4,) the child's orientation in the parent's frame


class RobotFrames:
    def __init__(self, urdf_path: str | Path):
        self.urdf_text = Path(urdf_path).read_text()
        self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        root = ET.fromstring(self.urdf_text)
        joints = list(root.iter("joint"))
        self.edges = [(j.find("parent").get("link"), j.find("child").get("link"))
                      for j in joints]
        self.fixed = [j.get("type") == "fixed" for j in joints]
        self.root_link = root.find("link").get("name")
        self._frame = {}
        for parent, child in self.edges:
            for link in (parent, child):
                if link not in self._frame:
                    self._frame[link] = self.model.getFrameId(link, pin.FrameType.BODY)
        self._q_index = {self.model.names[j]: self.model.joints[j].idx_q
                         for j in range(1, self.model.njoints)}

    def configuration(self, names: list[str], positions: list[float]) -> np.ndarray:
        """pinocchio's configuration vector from named joint positions (others neutral);
        KeyError names a joint the URDF does not have."""
        q = pin.neutral(self.model)
        for name, value in zip(names, positions):
            q[self._q_index[name]] = value
        return q

    def link_poses(self, names: list[str], positions: list[float]) -> dict[str, pin.SE3]:
        """Every link's pose in the root link's frame."""
        pin.framesForwardKinematics(self.model, self.data, self.configuration(names, positions))
        return {link: self.data.oMf[f].copy() for link, f in self._frame.items()}

    def transforms(self, names: list[str], positions: list[float],
                   fixed: bool | None = None) -> list[LinkTransform]:
        """One transform per URDF joint, parent link to child link; ``fixed``: only the fixed
        joints' (True) or only the others' (False)."""
        poses = self.link_poses(names, positions)
        out = []
        for (parent, child), is_fixed in zip(self.edges, self.fixed):
            if fixed is not None and is_fixed != fixed:
                continue
            rel = poses[parent].actInv(poses[child])
            quat = pin.Quaternion(rel.rotation)
            out.append(LinkTransform(parent, child, np.array(rel.translation),
                                     np.array([quat.x, quat.y, quat.z, quat.w])))
        return out

    def moving_transforms(self, names: list[str], positions: list[float]
                          ) -> list[LinkTransform]:
        """``/tf``: the transforms of the joints that move."""
        return self.transforms(names, positions, fixed=False)

    def static_transforms(self) -> list[LinkTransform]:
        """``/tf_static``: the fixed joints' transforms (no joint position changes them)."""
        return self.transforms([], [], fixed=True)
