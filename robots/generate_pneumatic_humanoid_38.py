"""Writes robots/pneumatic_humanoid_38.urdf and robots/pneumatic_humanoid_38.toml: the layout of
the seed's full robot, 38 pneumatic joints with a potentiometer each (seed 5.1: Diego has 38
potentiometers), so networks sized for J = 38 (Table 5.2: 38 branches 5-10-5, then
190-240-70-38) train and run on a simulated robot of that size.

usage: python3 robots/generate_pneumatic_humanoid_38.py

The robot is fixed at the pelvis. Joints (38): torso pitch/roll/yaw (3); neck lower pitch, upper
pitch, roll, yaw (4); jaw (1); per side shoulder flexion/abduction/rotation, elbow, forearm
rotation, wrist flexion/deviation, hand, thumb (9 x 2); per side hip flexion/abduction/rotation,
knee, ankle flexion/inversion (6 x 2). Segment masses follow Winter's fractions for a 30 kg,
1.30 m child (PARAMETERS.md section 4); segments are ellipsoids of those masses. Actuators are
Festo DSNU sizes by joint class, linkages centred on each range, as in pneumatic_arm.toml.
"""
import math

M = 30.0
H = 1.30


def ellipsoid_inertia(m, a, b, c):
    return (m * (b * b + c * c) / 5, m * (a * a + c * c) / 5, m * (a * a + b * b) / 5)


# class: (bore, rod, base pivot a, rod pivot b, stroke, friction Fs Fc beta, gains kp ki kd ku)
CLASSES = {
    "large": (0.032, 0.012, 0.030, 0.200, 0.100, (32, 20, 120), (4, 2, 0.2, 1)),
    "medium": (0.025, 0.010, 0.025, 0.150, 0.060, (19.5, 12.2, 73), (4, 2, 0.2, 1)),
    "small": (0.012, 0.006, 0.015, 0.080, 0.040, (4.5, 2.8, 17), (3, 1.5, 0.1, 1)),
    "tiny": (0.008, 0.004, 0.008, 0.040, 0.025, (2.0, 1.3, 8), (2, 1, 0.1, 1)),
}

links = []   # (name, mass, com(z), semi-axes)
joints = []  # (name, parent, child, xyz, axis, lo, hi, class, damping)


def link(name, mass, length, radius, down=True):
    links.append((name, mass, -length / 2 if down else length / 2, (radius, radius, length / 2)))


def virtual(name):
    links.append((name, 0.0, 0.0, None))


def chain(names_axes, parent, first_child, xyz, ranges, klass, damping, end_link):
    """Consecutive 1-DoF joints at one point; the last moves `end_link`."""
    p = parent
    for i, ((jname, axis), (lo, hi)) in enumerate(zip(names_axes, ranges)):
        last = i == len(names_axes) - 1
        child = end_link if last else f"{jname}_link"
        if not last:
            virtual(child)
        joints.append((jname, p, child, xyz if i == 0 else (0, 0, 0), axis, lo, hi, klass, damping))
        p = child
    return p


def main():
    links.append(("pelvis", 0.14 * M, 0.0, (0.10, 0.13, 0.08)))
    link("chest", 0.355 * M, 0.30, 0.12, down=False)
    chain([("torso_pitch", "0 1 0"), ("torso_roll", "1 0 0"), ("torso_yaw", "0 0 1")], "pelvis",
          None, (0, 0, 0.08), [(-0.3, 0.3), (-0.2, 0.2), (-0.4, 0.4)], "large", 0.2, "chest")
    link("head", 0.081 * M, 0.20, 0.08, down=False)
    chain([("neck_lower_pitch", "0 1 0"), ("neck_upper_pitch", "0 1 0"), ("neck_roll", "1 0 0"),
           ("neck_yaw", "0 0 1")], "chest", None, (0, 0, 0.32),
          [(-0.4, 0.4), (-0.4, 0.4), (-0.3, 0.3), (-0.9, 0.9)], "medium", 0.1, "head")
    link("jaw", 0.1, 0.06, 0.03)
    joints.append(("jaw", "head", "jaw", (0.05, 0, 0.02), "0 1 0", 0.0, 0.4, "tiny", 0.05))
    for side, s in (("left", 1), ("right", -1)):
        link(f"{side}_upper_arm", 0.028 * M, 0.242, 0.042)
        chain([(f"{side}_shoulder_flexion", "0 1 0"), (f"{side}_shoulder_abduction", "1 0 0"),
               (f"{side}_shoulder_rotation", "0 0 1")], "chest", None, (0, s * 0.14, 0.28),
              [(-2.0, 0.6), (-0.3, 2.0) if s > 0 else (-2.0, 0.3), (-1.2, 1.2)], "large", 0.1,
              f"{side}_upper_arm")
        link(f"{side}_forearm", 0.015 * M, 0.190, 0.035)
        chain([(f"{side}_elbow_flexion", "0 1 0"), (f"{side}_forearm_rotation", "0 0 1")],
              f"{side}_upper_arm", None, (0, 0, -0.242), [(-2.4, 0.0), (-1.3, 1.3)], "medium", 0.1,
              f"{side}_forearm")
        link(f"{side}_palm", 0.155, 0.090, 0.031)
        chain([(f"{side}_wrist_flexion", "0 1 0"), (f"{side}_wrist_deviation", "1 0 0")],
              f"{side}_forearm", None, (0, 0, -0.190), [(-1.0, 1.0), (-0.4, 0.4)], "small", 0.1,
              f"{side}_palm")
        link(f"{side}_fingers", 0.08, 0.05, 0.02)
        joints.append((f"{side}_hand", f"{side}_palm", f"{side}_fingers", (0, 0, -0.09), "1 0 0",
                       0.0, 1.4, "tiny", 0.05))
        link(f"{side}_thumb", 0.02, 0.04, 0.01)
        joints.append((f"{side}_thumb", f"{side}_palm", f"{side}_thumb", (0.02, 0, -0.03), "0 0 1",
                       0.0, 1.2, "tiny", 0.05))
        link(f"{side}_thigh", 0.10 * M, 0.32, 0.06)
        chain([(f"{side}_hip_flexion", "0 1 0"), (f"{side}_hip_abduction", "1 0 0"),
               (f"{side}_hip_rotation", "0 0 1")], "pelvis", None, (0, s * 0.08, -0.06),
              [(-1.8, 0.4), (-0.3, 0.8) if s > 0 else (-0.8, 0.3), (-0.6, 0.6)], "large", 0.2,
              f"{side}_thigh")
        link(f"{side}_shank", 0.0465 * M, 0.30, 0.045)
        joints.append((f"{side}_knee", f"{side}_thigh", f"{side}_shank", (0, 0, -0.32), "0 1 0",
                       0.0, 2.2, "medium", 0.2))
        link(f"{side}_foot", 0.0145 * M, 0.06, 0.04)
        chain([(f"{side}_ankle_flexion", "0 1 0"), (f"{side}_ankle_inversion", "1 0 0")],
              f"{side}_shank", None, (0, 0, -0.30), [(-0.6, 0.6), (-0.3, 0.3)], "small", 0.1,
              f"{side}_foot")
    assert len(joints) == 38, len(joints)

    out = ['<?xml version="1.0"?>',
           "<!-- Generated by robots/generate_pneumatic_humanoid_38.py; see it for the sources. -->",
           '<robot name="pneumatic_humanoid_38">']
    for name, m, cz, axes in links:
        out.append(f'  <link name="{name}">')
        if m > 0:
            ixx, iyy, izz = ellipsoid_inertia(m, *axes)
            out.append(f'    <inertial><origin xyz="0 0 {cz:.6g}"/><mass value="{m:.6g}"/>'
                       f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>')
        out.append("  </link>")
    for name, parent, child, xyz, axis, lo, hi, klass, damping in joints:
        out.append(f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                   f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/><axis xyz="{axis}"/>'
                   f'<limit lower="{lo}" upper="{hi}" effort="30" velocity="6"/><dynamics damping="{damping}"/></joint>')
    out.append("</robot>")
    with open("robots/pneumatic_humanoid_38.urdf", "w") as f:
        f.write("\n".join(out) + "\n")

    toml = ["# Generated by robots/generate_pneumatic_humanoid_38.py: the 38-joint layout of the seed's",
            "# full robot, actuators and gains by joint class. See pneumatic_arm.toml for the arm alone.",
            'urdf = "pneumatic_humanoid_38.urdf"', 'hand_joint = "left_hand"', 'grasp_frame = "left_palm"',
            "physics_hz = 1000.0", "control_hz = 100.0", "max_joint_speed_rad_s = 40.0", ""]
    for name, parent, child, xyz, axis, lo, hi, klass, damping in joints:
        bore, rod, a, b, stroke, (fs, fc, beta), (kp, ki, kd, ku) = CLASSES[klass]
        mid = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        # Scale the rod pivot so the travel fits the stroke with a margin.
        def travel(bb):
            ll = lambda phi: math.sqrt(a * a + bb * bb - 2 * a * bb * math.cos(phi))
            return ll(math.pi / 2 + half) - ll(math.pi / 2 - half)
        while travel(b) > 0.9 * stroke and b > 2 * a:
            b *= 0.9
        phi0 = math.pi / 2 - mid
        toml += ["[[joint]]", f'name = "{name}"', "pot_gain = 0.95", f"pot_offset = {2.5 - 0.95 * mid:.4f}",
                 f"initial_rad = {min(max(0.0, lo), hi)}", "",
                 "[joint.actuator]", "max_substep_secs = 0.0005", "",
                 "[joint.actuator.cylinder]", f"bore_m = {bore}", f"rod_m = {rod}", f"stroke_m = {stroke}",
                 "dead_volume_ext_m3 = 3.0e-6", "dead_volume_flex_m3 = 3.0e-6", "",
                 "[joint.actuator.linkage]", f"base_pivot_m = {a}", f"rod_pivot_m = {b:.4f}",
                 f"angle_offset_rad = {phi0:.4f}", "reversed = false", "",
                 "[joint.actuator.friction]", f"static_n = {fs}", f"coulomb_n = {fc}",
                 f"viscous_ns_per_m = {beta}", "stribeck_velocity = 0.01", "smoothing_velocity = 0.001", "",
                 "[joint.pid]", f"kp = {kp}", f"ki = {ki}", f"kd = {kd}", f"ku = {ku}",
                 "integral_limit_volts = 1.5", ""]
    with open("robots/pneumatic_humanoid_38.toml", "w") as f:
        f.write("\n".join(toml))


if __name__ == "__main__":
    main()
