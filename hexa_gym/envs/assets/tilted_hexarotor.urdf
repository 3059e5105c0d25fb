<?xml version="1.0"?>
<!-- Passively tilted hexarotor of the paper (Table 1, corrected; see docs/paper-notes.md#corrected-table-1).
     The inertial numbers must equal hexa_gym.params.HexarotorParams' defaults (tests/test_assets.py checks it);
     the env overwrites mass and inertia from the params it is given, so the params stay the single source of truth.
     Visual: hub, six arms of L = 0.215 m at k*60 deg, rotor discs tilted by (-1)^k * 20 deg about their arm
     (red: k even, blue: k odd). Collision: one box whose bottom sits 0.1 m below the centre of mass (landing gear). -->
<robot name="tilted_hexarotor">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.0347563" ixy="0" ixz="0" iyy="0.0458929" iyz="0" izz="0.0977"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.05"/></geometry>
      <material name="body"><color rgba="0.2 0.2 0.25 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.107500 0.000000 0" rpy="0 0 0.000000"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.215000 0.000000 0.02" rpy="0.349066 0 0.000000"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor0"><color rgba="0.85 0.2 0.2 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="0.053750 0.093098 0" rpy="0 0 1.047198"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.107500 0.186195 0.02" rpy="-0.349066 0 1.047198"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor1"><color rgba="0.2 0.4 0.85 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="-0.053750 0.093098 0" rpy="0 0 2.094395"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="-0.107500 0.186195 0.02" rpy="0.349066 0 2.094395"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor2"><color rgba="0.85 0.2 0.2 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="-0.107500 0.000000 0" rpy="0 0 3.141593"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="-0.215000 0.000000 0.02" rpy="-0.349066 0 3.141593"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor3"><color rgba="0.2 0.4 0.85 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="-0.053750 -0.093098 0" rpy="0 0 4.188790"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="-0.107500 -0.186195 0.02" rpy="0.349066 0 4.188790"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor4"><color rgba="0.85 0.2 0.2 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="0.053750 -0.093098 0" rpy="0 0 5.235988"/>
      <geometry><box size="0.215 0.02 0.015"/></geometry>
      <material name="arm"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.107500 -0.186195 0.02" rpy="-0.349066 0 5.235988"/>
      <geometry><cylinder radius="0.09" length="0.005"/></geometry>
      <material name="rotor5"><color rgba="0.2 0.4 0.85 0.8"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
    </collision>
  </link>
</robot>
