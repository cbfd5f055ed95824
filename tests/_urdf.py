"""URDF files written by the tests (tests/test_urdf.py; tests/test_docs.py's URDF page needs one):
joints as ``J`` rows, their URDF text, and two arms the way their makers' packages write them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

PI = math.pi


@dataclass
class J:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple | None = (0.0, 0.0, 1.0)
    limits: tuple | None = (-2 * PI, 2 * PI)
    mimic: str | None = None


def urdf_text(name: str, joints: list[J], extra_links: tuple[str, ...] = ()) -> str:
    links = []
    for j in joints:
        for link in (j.parent, j.child):
            if link not in links:
                links.append(link)
    links += [lk for lk in extra_links if lk not in links]
    out = ['<?xml version="1.0"?>', f'<robot name="{name}">']
    out += [f'  <link name="{lk}"><inertial><mass value="1"/></inertial></link>' for lk in links]
    for j in joints:
        out.append(f'  <joint name="{j.name}" type="{j.type}">')
        out.append(f'    <parent link="{j.parent}"/>\n    <child link="{j.child}"/>')
        out.append(f'    <origin xyz="{" ".join(repr(float(v)) for v in j.xyz)}" '
                   f'rpy="{" ".join(repr(float(v)) for v in j.rpy)}"/>')
        if j.type != "fixed" and j.axis is not None:
            out.append(f'    <axis xyz="{" ".join(repr(float(v)) for v in j.axis)}"/>')
        if j.type == "revolute" and j.limits is not None:
            out.append(f'    <limit lower="{j.limits[0]!r}" upper="{j.limits[1]!r}" effort="10" velocity="1"/>')
        if j.mimic:
            out.append(f'    <mimic joint="{j.mimic}" multiplier="1"/>')
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write(tmp_path: Path, name: str, joints: list[J], **kw) -> Path:
    path = tmp_path / f"{name}.urdf"
    path.write_text(urdf_text(name, joints, **kw))
    return path


def ur5_joints(wrist3_type="revolute") -> list[J]:
    """UR5 the way Universal Robots' ur_description writes it: axes along z, joints turned with rpy."""
    d1, a2, a3, d4, d5, d6 = 0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823
    return [
        J("base_link-base_link_inertia", "fixed", "base_link", "base_link_inertia", rpy=(0, 0, PI)),
        J("shoulder_pan_joint", "revolute", "base_link_inertia", "shoulder_link", xyz=(0, 0, d1)),
        J("shoulder_lift_joint", "revolute", "shoulder_link", "upper_arm_link", rpy=(PI / 2, 0, 0)),
        J("elbow_joint", "revolute", "upper_arm_link", "forearm_link", xyz=(a2, 0, 0), limits=(-PI, PI)),
        J("wrist_1_joint", "revolute", "forearm_link", "wrist_1_link", xyz=(a3, 0, d4)),
        J("wrist_2_joint", "revolute", "wrist_1_link", "wrist_2_link", xyz=(0, -d5, -1.941e-11), rpy=(PI / 2, 0, 0)),
        J("wrist_3_joint", wrist3_type, "wrist_2_link", "wrist_3_link", xyz=(0, d6, -1.688e-11),
          rpy=(PI / 2, PI, PI)),
        J("wrist_3-flange", "fixed", "wrist_3_link", "flange", rpy=(0, -PI / 2, -PI / 2)),
        J("flange-tool0", "fixed", "flange", "tool0", rpy=(PI / 2, 0, PI / 2)),
        J("base_link-base_fixed_joint", "fixed", "base_link", "base", rpy=(0, 0, PI)),
    ]


def kuka_joints(mid_fixed=False) -> list[J]:
    """A KUKA KR 6 R900 sixx the way kuka_experimental writes it: axes along x or y, some negative."""
    deg = math.radians
    js = [
        J("joint_a1", "revolute", "base_link", "link_1", xyz=(0, 0, 0.400), axis=(0, 0, -1), limits=(deg(-170), deg(170))),
        J("joint_a2", "revolute", "link_1", "link_2", xyz=(0.025, 0, 0), axis=(0, 1, 0), limits=(deg(-190), deg(45))),
        J("joint_a3", "revolute", "link_2", "link_3", xyz=(0.455, 0, 0), axis=(0, 1, 0), limits=(deg(-120), deg(156))),
        J("joint_a4", "revolute", "link_3", "link_4", xyz=(0, 0, 0.035), axis=(-1, 0, 0), limits=(deg(-185), deg(185))),
        J("joint_a5", "revolute", "link_4", "link_5", xyz=(0.420, 0, 0), axis=(0, 1, 0), limits=(deg(-120), deg(120))),
        J("joint_a6", "revolute", "link_5", "link_6", xyz=(0.080, 0, 0), axis=(-1, 0, 0), limits=(deg(-350), deg(350))),
        J("joint_a6-tool0", "fixed", "link_6", "tool0", rpy=(0, PI / 2, 0)),
    ]
    if mid_fixed:
        # A fixed joint inside the chain (a sensor plate between links 3 and 4), turned and shifted.
        # The same machine: plate and joint origins compose to joint_a4's xyz (0, 0, 0.035), no rotation.
        js[3] = J("joint_a4", "revolute", "plate", "link_4", xyz=(0.01, -0.02, 0.005), rpy=(0, 0, PI / 2),
                  axis=(-1, 0, 0), limits=js[3].limits)
        js.insert(3, J("link_3-plate", "fixed", "link_3", "plate", xyz=(0.02, 0.01, 0.03), rpy=(0, 0, -PI / 2)))
    return js


def pinocchio_fk(pin, path: Path, chain):
    """pinocchio's FK of the URDF at ``path`` (an independent reader and FK): q of the chain's
    movable joints (base first) -> the tip link in the base link, 4x4."""
    import math

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    slots = [(model.joints[model.getJointId(j.name)].idx_q, model.joints[model.getJointId(j.name)].nq)
             for j in chain.movable]
    base, tip = (model.getFrameId(link, pin.FrameType.BODY) for link in (chain.base_link, chain.tip_link))

    def fk(q):
        full = pin.neutral(model)
        for (i, nq), v in zip(slots, q):
            full[i:i + nq] = (math.cos(v), math.sin(v)) if nq == 2 else (v,)  # continuous: (cos, sin)
        pin.forwardKinematics(model, data, full)
        pin.updateFramePlacements(model, data)
        return (data.oMf[base].inverse() * data.oMf[tip]).homogeneous

    return fk
