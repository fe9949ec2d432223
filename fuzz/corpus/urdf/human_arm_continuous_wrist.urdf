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
  </link>
  <joint name="shoulder_flexion" type="revolute">
    <parent link="torso"/>
    <child link="shoulder_flexion_link"/>
    <origin xyz="0 0.19 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="1.0472" effort="80" velocity="8"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="shoulder_flexion_link">
  </link>
  <joint name="shoulder_abduction" type="revolute">
    <parent link="shoulder_flexion_link"/>
    <child link="shoulder_abduction_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5236" upper="3.1416" effort="80" velocity="8"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="shoulder_abduction_link">
  </link>
  <joint name="shoulder_rotation" type="revolute">
    <parent link="shoulder_abduction_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2217" upper="1.5708" effort="80" velocity="8"/>
    <dynamics damping="0.1" friction="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.163" rpy="0 0 0"/>
      <mass value="1.96345794"/>
      <inertia ixx="0.0116649036" ixy="0" ixz="0" iyy="0.0116649036" iyz="0" izz="0.00246296164"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.163" rpy="0 0 0"/>
      <geometry><cylinder radius="0.056" length="0.326"/></geometry>
    </visual>
  </link>
  <joint name="elbow_flexion" type="revolute">
    <parent link="upper_arm"/>
    <child link="elbow_flexion_link"/>
    <origin xyz="0 0 -0.326" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.618" upper="0.0" effort="80" velocity="8"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="elbow_flexion_link">
  </link>
  <joint name="forearm_pronation" type="revolute">
    <parent link="elbow_flexion_link"/>
    <child link="forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3963" upper="1.3963" effort="80" velocity="8"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.128" rpy="0 0 0"/>
      <mass value="1.13279256"/>
      <inertia ixx="0.00423392549" ixy="0" ixz="0" iyy="0.00423392549" iyz="0" izz="0.00104398163"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.128" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048" length="0.256"/></geometry>
    </visual>
  </link>
  <joint name="wrist_flexion" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_flexion_link"/>
    <origin xyz="0 0 -0.256" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.3963" upper="1.2217" effort="80" velocity="8"/>
    <dynamics damping="0.02" friction="0"/>
  </joint>
  <link name="wrist_flexion_link">
  </link>
  <joint name="wrist_deviation" type="continuous">
    <parent link="wrist_flexion_link"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5236" upper="0.3491" effort="80" velocity="8"/>
    <dynamics damping="0.02" friction="0"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 -0.0945" rpy="0 0 0"/>
      <mass value="0.419611699"/>
      <inertia ixx="0.000846461699" ixy="0" ixz="0" iyy="0.000846461699" iyz="0" izz="0.000194028449"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0945" rpy="0 0 0"/>
      <geometry><cylinder radius="0.034" length="0.189"/></geometry>
    </visual>
  </link>
  <joint name="grasp_fixed" type="fixed">
    <parent link="hand"/>
    <child link="grasp"/>
    <origin xyz="0 0 -0.0945" rpy="0 0 0"/>
  </joint>
  <link name="grasp">
  </link>
</robot>
