<?xml version="1.0"?>
<!--
  The 7-DoF human arm of the seed's Chapter 4 simulations (section 4.4): shoulder 3 DoF
  (flexion/extension, abduction/adduction, internal/external rotation), elbow 2 DoF (flexion,
  pronation/supination), wrist 2 DoF (flexion/extension, radial/ulnar deviation). Each multi-DoF
  joint is a chain of 1-DoF revolute joints joined by zero-length massless links (appendix A).

  Links are solid ellipsoids of ice, density 917 kg/m^3 (seed 4.4), semi-axes (r, r, L/2):
  m = 4/3 pi r r (L/2) rho, I = m diag(r^2 + (L/2)^2, r^2 + (L/2)^2, 2 r^2) / 5 about the centre.
  Lengths L are adult (H = 1.75 m, M = 70 kg) segment lengths from Winter's Table 4.1; r is the
  radius of the prolate ice ellipsoid with Winter's segment mass (see PARAMETERS.md section 4):
    upper arm  L = 0.326 m, r = 56 mm  -> m = 1.9635 kg
    forearm    L = 0.256 m, r = 48 mm  -> m = 1.1328 kg
    hand       L = 0.189 m, r = 34 mm  -> m = 0.4196 kg
  The torso (root, fixed to the world) is an ice ellipsoid with semi-axes 0.10 x 0.15 x 0.25 m.

  Frames: x forward, y to the left, z up; zero angles = arm hanging along -z. Positive rotations
  follow the right-hand rule about +x / +y / +z, so shoulder and elbow flexion are negative angles
  about +y (the limb swings forward, to +x). Ranges follow AAOS norms (PARAMETERS.md section 4).
  Viscous friction eta (A.47) as <dynamics damping>, N m s/rad.
-->
<robot name="human_arm_7dof">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="14.4042023"/>
      <inertia ixx="0.244871439" ixy="0" ixz="0" iyy="0.208860934" iyz="0" izz="0.0936273151"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.5"/></geometry>
    </visual>
  </li