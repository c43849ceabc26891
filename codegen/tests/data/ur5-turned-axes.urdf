<?xml version="1.0"?>
<!-- Test-only: the arm of robots/ur5.toml with every joint axis off z (y, -x, -z, x, -y, and z
     under a frame turned by 0.7 rad), compensating joint origins, a fixed base_link_inertia
     frame, an upper arm split into two bodies joined by a fixed joint, a massless side link,
     and a continuous wrist 3. Generated from the DH numbers; its dynamics must equal the DH
     file's. -->
<robot name="UR5 turned axes" xmlns:codegen="urn:ur5-fgstsm:codegen">
  <codegen:chain base="base_link" tip="tool0"/>
  <link name="base_link"/>
  <link name="base"/>
  <joint name="base_link-base_fixed_joint" type="fixed"><parent link="base_link"/><child link="base"/><origin xyz="0 0 0" rpy="0 0 3.1415926536"/></joint>
  <joint name="base_link-base_link_inertia" type="fixed"><parent link="base_link"/><child link="base_link_inertia"/><origin xyz="0 0 0" rpy="0 0 3.1415926536"/></joint>
  <link name="base_link_inertia"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963268 0 3.1415926536"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.02561 0.00193" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.014972358333333331" ixy="0.0" ixz="0.0" iyy="0.01040625" iyz="0.0" izz="0.014972358333333331"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 1.5707963268 0"/>
    <axis xyz="-1.0 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.11336 0 -0.16249999999999998"/>
      <mass value="3.3572000000000006"/>
      <inertia ixx="0.05994875104166665" ixy="0.0" ixz="0.0" iyy="0.05994875104166665" iyz="0.0" izz="0.0075537"/>
    </inertial>
  </link>
  <joint name="upper_arm_tube_joint" type="fixed">
    <parent link="upper_arm_link"/>
    <child link="upper_arm_tube"/>
    <origin xyz="-0.2 0.01 0.05" rpy="0.3 -0.2 0.5"/>
  </joint>
  <link name="upper_arm_tube">
    <inertial>
      <origin xyz="0.011046440432384542 -0.1379306695280025 -0.2756391794873179" rpy="0 0 0"/>
      <mass value="5.0358"/>
      <inertia ixx="0.05788074441746803" ixy="-0.003014837146205588" ixz="-0.009746148891409451" iyy="0.055553579908371474" iyz="-0.014208393419270472" izz="0.014016877757493815"/>
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_tube"/>
    <child link="forearm_link"/>
    <origin xyz="0.07295124604386023 -0.24758365105250202 -0.4462123389510436" rpy="1.6416997926174013 -1.2119236721183555 0.9695669802198079"/>
    <axis xyz="0 0 -1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.24225 0 -0.0265" rpy="3.1415926536 0 0"/>
      <mass value="2.33"/>
      <inertia ixx="0.004095" ixy="0.0" ixz="0.0" iyy="0.031216803515624995" iyz="0.0" izz="0.031216803515624995"/>
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 1.5707963268 -3.1415926536"/>
    <axis xyz="1.0 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0.10735 -0.01634 0" rpy="0 1.5707963268 -1.5707963268"/>
      <mass value="1.219"/>
      <inertia ixx="0.002013889583333333" ixy="0.0" ixz="0.0" iyy="0.0021942" iyz="0.0" izz="0.002013889583333333"/>
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.10915 0 0" rpy="0 1.5707963268 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 -0.09285 0.01634" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0018310395833333333" ixy="0.0" ixz="0.0" iyy="0.0021942" iyz="0.0" izz="0.0018310395833333333"/>
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="continuous">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 -0.09465 0" rpy="0 0 0.7"/>
    <axis xyz="0 0 1"/>
    <limit effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.081141" rpy="0 0 -0.7"/>
      <mass value="0.1879"/>
      <inertia ixx="8.062475833333332e-05" ixy="0.0" ixz="0.0" iyy="8.062475833333332e-05" iyz="0.0" izz="0.0001321171875"/>
    </inertial>
  </link>
  <joint name="wrist_3_link-ee_link" type="fixed"><parent link="wrist_3_link"/><child link="ee_link"/><origin xyz="0 0.0823 0" rpy="0 0 1.5707963268"/></joint>
  <link name="ee_link"/>
  <joint name="wrist_3-tool0" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 -0.7"/>
  </joint>
  <link name="tool0"/>
</robot>
