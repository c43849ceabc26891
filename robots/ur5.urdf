<?xml version="1.0"?>
<!--
  Robot description: UR5 (CB3), the same arm as robots/ur5.toml, written from the same cited
  numbers (see <codegen:source>). Units: SI (m, kg, kg·m², rad, rad/s, N·m).
  Provenance: UR5 (CB3) default: DH, masses, COMs = Universal Robots 'DH parameters for
  calculations of kinematics and dynamics' page (UR5 row); inertia tensors = cylinder
  approximations from Universal Robots' own ROS2 description
  (UniversalRobots/Universal_Robots_ROS2_Description config/ur5/physical_parameters.yaml).

  Layout: link i's frame sits on joint i's axis (z along it) where DH frame i-1 is, turned by
  q_i: joint i+1's origin is DH row i, Tz(d_i)·Tx(a_i)·Rx(alpha_i), written as xyz = (a_i, 0,
  d_i) and rpy = (alpha_i, 0, 0); only d1 sits on the pan joint's own origin. So
  DH frame i = link i frame · Tz(d_i)·Tx(a_i)·Rx(alpha_i) (i >= 2; frame 1 = shoulder_link
  · Rx(alpha1)), each link's <inertial> is the DH file's COM moved into the link frame with the
  DH inertia tensor unchanged in axes turned by rpy = (alpha_i, 0, 0), and the joint angles and
  their zeros are the DH file's (all DH offsets are 0). Angles are written as 1.570796327
  (pi/2 to 10 digits; the reader snaps rotation entries within 1e-9 of 0 and ±1).
-->
<robot name="UR5 (CB3)" xmlns:codegen="urn:ur5-fgstsm:codegen">
  <codegen:source>DH, masses and COMs: Universal Robots support article "DH Parameters for calculations of kinematics and dynamics" (https://www.universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/), UR5 (CB3) row (the CB3 rows are not legible in the stored copy of the page; the same numbers are in the ROS2 description below, whose COM block cites the page, and in roboticstoolbox-python 1.5.0 models.DH.UR5 apart from two typos there: d1=0.089459, m6=0.1897). Inertia tensors: cylinder approximations from UniversalRobots/Universal_Robots_ROS2_Description config/ur5/physical_parameters.yaml (tag 2.4.5, commit 2221ec0f720fb1af99339eb891639b499b62f1da; unchanged in the 2025 revision 3426d67483649aae5515acadce69bfe471f2c935), rotated into the DH frames. Joint limits: UniversalRobots/Universal_Robots_ROS2_Description config/ur5/joint_limits.yaml (tag 2.4.5, commit 2221ec0f720fb1af99339eb891639b499b62f1da); elbow position limit is the yaml's artificial +-180 deg (MoveIt).</codegen:source>
  <!-- gravitational acceleration in the base frame (m/s²); base z points up -->
  <codegen:gravity xyz="0 0 -9.81"/>
  <link name="base_link"/>
  <!-- joint 1: base_link at the robot base, z up; the pan axis is base z, the shoulder frame at
       the height d1 = 0.089159 m (DH row 1). -->
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 -0.02561" rpy="1.570796327 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.014972358333333331" ixy="0.0" ixz="0.0" iyy="0.01040625" iyz="0.0" izz="0.014972358333333331"/>
    </inertial>
  </link>
  <!-- joint 2: DH row 1 carries on: Tx(a1 = 0)·Rx(alpha1 = pi/2) -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.0151074" ixy="0.0" ixz="0.0" iyy="0.13388583541666665" iyz="0.0" izz="0.13388583541666665"/>
    </inertial>
  </link>
  <!-- joint 3: Tz(d2 = 0)·Tx(a2 = -0.425)·Rx(alpha2 = 0) -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.24225 0 0.0265" rpy="0 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.004095" ixy="0.0" ixz="0.0" iyy="0.031216803515624995" iyz="0.0" izz="0.031216803515624995"/>
    </inertial>
  </link>
  <!-- joint 4: Tz(d3 = 0)·Tx(a3 = -0.39225)·Rx(alpha3 = 0) -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 0.10735" rpy="1.570796327 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.002013889583333333" ixy="0.0" ixz="0.0" iyy="0.0021942" iyz="0.0" izz="0.002013889583333333"/>
    </inertial>
  </link>
  <!-- joint 5: Tz(d4 = 0.10915)·Tx(a4 = 0)·Rx(alpha4 = pi/2) -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 0.09285" rpy="-1.570796327 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0018310395833333333" ixy="0.0" ixz="0.0" iyy="0.0021942" iyz="0.0" izz="0.0018310395833333333"/>
    </inertial>
  </link>
  <!-- joint 6: Tz(d5 = 0.09465)·Tx(a5 = 0)·Rx(alpha5 = -pi/2) -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.081141" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.062475833333332e-05" ixy="0.0" ixz="0.0" iyy="8.062475833333332e-05" iyz="0.0" izz="0.0001321171875"/>
    </inertial>
  </link>
  <!-- the flange: Tz(d6 = 0.0823) from the wrist 3 frame (DH row 6, a6 = alpha6 = 0), in the
       ROS-Industrial orientation (x out of the flange); tool0 turns it back, so tool0 is DH
       frame 6 (z out of the flange), the frame forward kinematics report. -->
  <joint name="wrist_3_link-flange_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0823" rpy="0 -1.570796327 -1.570796327"/>
  </joint>
  <link name="flange"/>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 1.570796327"/>
  </joint>
  <link name="tool0"/>
</robot>
