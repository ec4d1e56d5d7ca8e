<?xml version="1.0"?>
<!-- Cassie biped for Drake, written by drake_cassie.robot.write_model
     from the physical facts of Agility Robotics' published model.
     Springs and rod loop closures are added in code (AddCassie). -->
<robot name="cassie" xmlns:drake="http://drake.mit.edu">
  <link name="pelvis">
    <inertial>
      <origin xyz="0.05066 0.000346 0.02841" rpy="0 0 0"/>
      <mass value="10.33"/>
      <inertia ixx="0.085821" iyy="0.049222" izz="0.08626" ixy="1.276e-05" ixz="-0.00016022" iyz="-0.000414"/>
    </inertial>
    <visual name="pelvis_visual">
      <origin xyz="0.03 0 0.03" rpy="0 0 0"/>
      <geometry><drake:ellipsoid a="0.15" b="0.12" c="0.13"/></geometry>
      <material name="pelvis_color"><color rgba="0.8 0.8 0.85 1"/></material>
    </visual>
    <collision name="pelvis_collision">
      <origin xyz="0.03 0 0.03" rpy="0 0 0"/>
      <geometry><drake:ellipsoid a="0.15" b="0.12" c="0.13"/></geometry>
    </collision>
  </link>
  <link name="left_hip_roll">
    <inertial>
      <origin xyz="-0.01793 0.0001 -0.04428" rpy="0 0 0"/>
      <mass value="1.82"/>
      <inertia ixx="0.003431" iyy="0.003793" izz="0.002135" ixy="-6.65e-07" ixz="-0.00084" iyz="3.99e-06"/>
    </inertial>
    <visual name="left_hip_roll_visual_0">
      <origin xyz="0 0 -0.035" rpy="3.14159265 -0 1.57079633"/>
      <geometry><capsule radius="0.045" length="0.07"/></geometry>
      <material name="left_hip_roll_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_roll"/>
    <origin xyz="0.021 0.135 0" rpy="0 1.57079633 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.261799388" upper="0.392699082" effort="112.5" velocity="12.1474916"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="left_hip_roll_transmission">
    <actuator name="left_hip_roll_motor">
      <drake:rotor_inertia value="6.1e-05"/>
      <drake:gear_ratio value="25"/>
    </actuator>
    <joint name="left_hip_roll"/>
  </transmission>
  <link name="left_hip_yaw">
    <inertial>
      <origin xyz="0 -1e-05 -0.034277" rpy="0 0 0"/>
      <mass value="1.171"/>
      <inertia ixx="0.002443" iyy="0.002803" izz="0.000842" ixy="-4e-08" ixz="2.462e-07" iyz="-2.71e-08"/>
    </inertial>
    <visual name="left_hip_yaw_visual_0">
      <origin xyz="0 0 -0.045" rpy="3.14159265 -0 1.57079633"/>
      <geometry><capsule radius="0.04" length="0.09"/></geometry>
      <material name="left_hip_yaw_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_hip_yaw" type="revolute">
    <parent link="left_hip_roll"/>
    <child link="left_hip_yaw"/>
    <origin xyz="0 0 -0.07" rpy="0 -1.57079633 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.392699082" upper="0.392699082" effort="112.5" velocity="12.1474916"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="left_hip_yaw_transmission">
    <actuator name="left_hip_yaw_motor">
      <drake:rotor_inertia value="6.1e-05"/>
      <drake:gear_ratio value="25"/>
    </actuator>
    <joint name="left_hip_yaw"/>
  </transmission>
  <link name="left_hip_pitch">
    <inertial>
      <origin xyz="0.0586278457 4.93002402e-05 -0.0346790483" rpy="0 0 0"/>
      <mass value="5.59835"/>
      <inertia ixx="0.0114024852" iyy="0.030491614" izz="0.0305301292" ixy="-0.000267129675" ixz="0.000313990065" iyz="9.48214267e-06"/>
    </inertial>
    <visual name="left_hip_pitch_visual_0">
      <origin xyz="0.06 0 -0.05" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.08" length="0.12"/></geometry>
      <material name="left_hip_pitch_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_hip_pitch_collision_0">
      <origin xyz="0.06 0 -0.05" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.08" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_yaw"/>
    <child link="left_hip_pitch"/>
    <origin xyz="0 0 -0.09" rpy="0.785398163 1.57079633 -0.785398163"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="195.2" velocity="8.5084801"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="left_hip_pitch_transmission">
    <actuator name="left_hip_pitch_motor">
      <drake:rotor_inertia value="0.000365"/>
      <drake:gear_ratio value="16"/>
    </actuator>
    <joint name="left_hip_pitch"/>
  </transmission>
  <link name="left_knee">
    <inertial>
      <origin xyz="0.023 0.03207 -0.002181" rpy="0 0 0"/>
      <mass value="0.7578"/>
      <inertia ixx="0.001376" iyy="0.0010335" izz="0.0021637" ixy="-0.00039744" ixz="-4.085e-05" iyz="-5.374e-05"/>
    </inertial>
    <visual name="left_knee_visual_0">
      <origin xyz="0.03034 0.023705 0" rpy="-1.23917564 -1.57079633 -1.23917564"/>
      <geometry><capsule radius="0.03" length="0.0770050031"/></geometry>
      <material name="left_knee_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_hip_pitch"/>
    <child link="left_knee"/>
    <origin xyz="0.12 0 0.0045" rpy="0 -0 -9.47634627e-17"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.86233997" upper="-0.645771823" effort="195.2" velocity="8.5084801"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="left_knee_transmission">
    <actuator name="left_knee_motor">
      <drake:rotor_inertia value="0.000365"/>
      <drake:gear_ratio value="16"/>
    </actuator>
    <joint name="left_knee"/>
  </transmission>
  <link name="left_knee_spring">
    <inertial>
      <origin xyz="0.0836 0.0034 0" rpy="0 0 0"/>
      <mass value="0.186"/>
      <inertia ixx="5.215e-05" iyy="0.00041205" izz="0.0003669" ixy="6.87e-06" ixz="0" iyz="0"/>
    </inertial>
    <visual name="left_knee_spring_visual_0">
      <origin xyz="0.08 0.002 0" rpy="-0.0124973968 1.57079633 0.0124973968"/>
      <geometry><capsule radius="0.012" length="0.160049992"/></geometry>
      <material name="left_knee_spring_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_knee_spring_weld" type="fixed">
    <parent link="left_knee"/>
    <child link="left_knee_spring"/>
    <origin xyz="0.06068 0.08241 0" rpy="0 -0 0"/>
  </joint>
  <link name="left_shin">
    <inertial>
      <origin xyz="0.18338 0.001169 0.0002123" rpy="0 0 0"/>
      <mass value="0.577"/>
      <inertia ixx="0.00035939" iyy="0.014728" izz="0.014707" ixy="-0.00020981" ixz="2.266e-05" iyz="-1.2e-07"/>
    </inertial>
    <visual name="left_shin_visual_0">
      <origin xyz="0.055 -0.005 0" rpy="0.0217254477 1.57079633 -0.0217254477"/>
      <geometry><capsule radius="0.04" length="0.230217289"/></geometry>
      <material name="left_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_shin_collision_0">
      <origin xyz="0.055 -0.005 0" rpy="0.0217254477 1.57079633 -0.0217254477"/>
      <geometry><capsule radius="0.04" length="0.230217289"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="left_shin_visual_1">
      <origin xyz="0.275 -0.0115 0" rpy="-0.0545445025 1.57079633 0.0545445025"/>
      <geometry><capsule radius="0.027" length="0.211255769"/></geometry>
      <material name="left_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_shin_collision_1">
      <origin xyz="0.275 -0.0115 0" rpy="-0.0545445025 1.57079633 0.0545445025"/>
      <geometry><capsule radius="0.027" length="0.211255769"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="left_shin_visual_2">
      <origin xyz="0.19488 0.0225 0" rpy="0.0467616354 1.57079633 -0.0467616354"/>
      <geometry><capsule radius="0.025" length="0.481865809"/></geometry>
      <material name="left_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_shin_collision_2">
      <origin xyz="0.19488 0.0225 0" rpy="0.0467616354 1.57079633 -0.0467616354"/>
      <geometry><capsule radius="0.025" length="0.481865809"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="left_shin" type="revolute">
    <parent link="left_knee"/>
    <child link="left_shin"/>
    <origin xyz="0.06068 0.04741 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.34906585" upper="0.34906585" effort="0" velocity="100"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="left_tarsus">
    <inertial>
      <origin xyz="0.11046 -0.03058 -0.00131" rpy="0 0 0"/>
      <mass value="0.782"/>
      <inertia ixx="0.00039238" iyy="0.013595" izz="0.013674" ixy="0.00023651" ixz="-4.987e-05" iyz="-4.82e-06"/>
    </inertial>
    <visual name="left_tarsus_visual_0">
      <origin xyz="0.12 -0.035295 0.00046" rpy="-3.09884636 1.56661453 -3.14159265"/>
      <geometry><capsule radius="0.028" length="0.220203076"/></geometry>
      <material name="left_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_tarsus_collision_0">
      <origin xyz="0.12 -0.035295 0.00046" rpy="-3.09884636 1.56661453 -3.14159265"/>
      <geometry><capsule radius="0.028" length="0.220203076"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="left_tarsus_visual_1">
      <origin xyz="0.124 -0.055 0.00046" rpy="2.96488639 1.56532019 3.14159265"/>
      <geometry><capsule radius="0.033" length="0.170660032"/></geometry>
      <material name="left_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_tarsus_collision_1">
      <origin xyz="0.124 -0.055 0.00046" rpy="2.96488639 1.56532019 3.14159265"/>
      <geometry><capsule radius="0.033" length="0.170660032"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="left_tarsus_visual_2">
      <origin xyz="0.319 -0.04 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.02" length="0.222"/></geometry>
      <material name="left_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_tarsus_collision_2">
      <origin xyz="0.319 -0.04 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.02" length="0.222"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="left_tarsus" type="revolute">
    <parent link="left_shin"/>
    <child link="left_tarsus"/>
    <origin xyz="0.43476 0.02 0" rpy="0 -0 3.84916985e-07"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.872664626" upper="2.96705973" effort="0" velocity="100"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="left_heel_spring">
    <inertial>
      <origin xyz="0.0957358317 -0.00196512391 -0.000601366032" rpy="0 0 0"/>
      <mass value="0.20435"/>
      <inertia ixx="3.54099902e-05" iyy="0.000293788953" izz="0.000277761252" ixy="2.73201332e-05" ixz="2.31219018e-06" iyz="-7.23138672e-07"/>
    </inertial>
    <visual name="left_heel_spring_visual_0">
      <origin xyz="0.055 0.002 0" rpy="-0.0181738105 1.57079633 0.0181738105"/>
      <geometry><capsule radius="0.01" length="0.110072703"/></geometry>
      <material name="left_heel_spring_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_heel_spring" type="revolute">
    <parent link="left_tarsus"/>
    <child link="left_heel_spring"/>
    <origin xyz="-0.01269 -0.03059 0.00092" rpy="-0.0689426599 -0.0369562171 2.72070936"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="0" velocity="100"/>
    <dynamics damping="0"/>
  </joint>
  <link name="left_foot_crank">
    <inertial>
      <origin xyz="0.0209448382 1.36030205e-05 -0.0039923301" rpy="0 0 0"/>
      <mass value="0.1854"/>
      <inertia ixx="2.82791668e-05" iyy="0.000152074068" izz="0.000164476934" ixy="3.82894219e-08" ixz="7.66985351e-06" iyz="-1.55463565e-08"/>
    </inertial>
    <visual name="left_foot_crank_visual_0">
      <origin xyz="0.0275 0 -0.003955" rpy="3.14159265 1.42795758 3.14159265"/>
      <geometry><capsule radius="0.012" length="0.0555658897"/></geometry>
      <material name="left_foot_crank_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="left_foot_crank" type="revolute">
    <parent link="left_tarsus"/>
    <child link="left_foot_crank"/>
    <origin xyz="0.058 -0.034 0.02275" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.44346095" upper="-0.523598776" effort="0" velocity="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.0190275849 0.0213883501 0.00410827355" rpy="0 0 0"/>
      <mass value="0.2091"/>
      <inertia ixx="0.000203014269" iyy="0.00028529046" izz="0.000460038444" ixy="0.000164113219" ixz="-3.07013976e-05" iyz="1.32696868e-05"/>
    </inertial>
    <visual name="left_foot_visual_0">
      <origin xyz="0.0084625 0.041199 0" rpy="-0.349066031 -1.57079633 -0.349066031"/>
      <geometry><capsule radius="0.02" length="0.159999904"/></geometry>
      <material name="left_foot_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="left_foot_leg_contact_0">
      <origin xyz="0.0084625 0.041199 0" rpy="-0.349066031 -1.57079633 -0.349066031"/>
      <geometry><capsule radius="0.02" length="0.159999904"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_contact_0">
      <origin xyz="0.069746 -0.010224 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_contact_1">
      <origin xyz="0.069746 -0.010224 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_contact_2">
      <origin xyz="-0.052821 0.092622 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="left_foot_contact_3">
      <origin xyz="-0.052821 0.092622 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="left_foot" type="revolute">
    <parent link="left_tarsus"/>
    <child link="left_foot"/>
    <origin xyz="0.408 -0.04 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.44346095" upper="-0.523598776" effort="45" velocity="11.5191731"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="left_foot_transmission">
    <actuator name="left_foot_motor">
      <drake:rotor_inertia value="4.9e-06"/>
      <drake:gear_ratio value="50"/>
    </actuator>
    <joint name="left_foot"/>
  </transmission>
  <link name="right_hip_roll">
    <inertial>
      <origin xyz="-0.01793 -0.0001 -0.04428" rpy="0 0 0"/>
      <mass value="1.82"/>
      <inertia ixx="0.003431" iyy="0.003793" izz="0.002135" ixy="6.65e-07" ixz="-0.00084" iyz="-3.99e-06"/>
    </inertial>
    <visual name="right_hip_roll_visual_0">
      <origin xyz="0 0 -0.035" rpy="3.14159265 -0 1.57079633"/>
      <geometry><capsule radius="0.045" length="0.07"/></geometry>
      <material name="right_hip_roll_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_roll"/>
    <origin xyz="0.021 -0.135 0" rpy="0 1.57079633 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.392699082" upper="0.261799388" effort="112.5" velocity="12.1474916"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="right_hip_roll_transmission">
    <actuator name="right_hip_roll_motor">
      <drake:rotor_inertia value="6.1e-05"/>
      <drake:gear_ratio value="25"/>
    </actuator>
    <joint name="right_hip_roll"/>
  </transmission>
  <link name="right_hip_yaw">
    <inertial>
      <origin xyz="0 1e-05 -0.034277" rpy="0 0 0"/>
      <mass value="1.171"/>
      <inertia ixx="0.002443" iyy="0.002803" izz="0.000842" ixy="4e-08" ixz="2.462e-07" iyz="2.71e-08"/>
    </inertial>
    <visual name="right_hip_yaw_visual_0">
      <origin xyz="0 0 -0.045" rpy="3.14159265 -0 1.57079633"/>
      <geometry><capsule radius="0.04" length="0.09"/></geometry>
      <material name="right_hip_yaw_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_hip_yaw" type="revolute">
    <parent link="right_hip_roll"/>
    <child link="right_hip_yaw"/>
    <origin xyz="0 0 -0.07" rpy="0 -1.57079633 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.392699082" upper="0.392699082" effort="112.5" velocity="12.1474916"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="right_hip_yaw_transmission">
    <actuator name="right_hip_yaw_motor">
      <drake:rotor_inertia value="6.1e-05"/>
      <drake:gear_ratio value="25"/>
    </actuator>
    <joint name="right_hip_yaw"/>
  </transmission>
  <link name="right_hip_pitch">
    <inertial>
      <origin xyz="0.0586278457 4.93002402e-05 0.0346790483" rpy="0 0 0"/>
      <mass value="5.59835"/>
      <inertia ixx="0.0114024852" iyy="0.030491614" izz="0.0305301292" ixy="-0.000267129675" ixz="-0.000313990065" iyz="-9.48214267e-06"/>
    </inertial>
    <visual name="right_hip_pitch_visual_0">
      <origin xyz="0.06 0 0.05" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.08" length="0.12"/></geometry>
      <material name="right_hip_pitch_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_hip_pitch_collision_0">
      <origin xyz="0.06 0 0.05" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.08" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_yaw"/>
    <child link="right_hip_pitch"/>
    <origin xyz="0 0 -0.09" rpy="0.785398163 1.57079633 -0.785398163"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.872664626" upper="1.3962634" effort="195.2" velocity="8.5084801"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="right_hip_pitch_transmission">
    <actuator name="right_hip_pitch_motor">
      <drake:rotor_inertia value="0.000365"/>
      <drake:gear_ratio value="16"/>
    </actuator>
    <joint name="right_hip_pitch"/>
  </transmission>
  <link name="right_knee">
    <inertial>
      <origin xyz="0.023 0.03207 0.002181" rpy="0 0 0"/>
      <mass value="0.7578"/>
      <inertia ixx="0.001376" iyy="0.0010335" izz="0.0021637" ixy="-0.00039744" ixz="4.085e-05" iyz="5.374e-05"/>
    </inertial>
    <visual name="right_knee_visual_0">
      <origin xyz="0.03034 0.023705 0" rpy="-1.23917564 -1.57079633 -1.23917564"/>
      <geometry><capsule radius="0.03" length="0.0770050031"/></geometry>
      <material name="right_knee_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_hip_pitch"/>
    <child link="right_knee"/>
    <origin xyz="0.12 0 -0.0045" rpy="0 -0 -9.47634627e-17"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.86233997" upper="-0.645771823" effort="195.2" velocity="8.5084801"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="right_knee_transmission">
    <actuator name="right_knee_motor">
      <drake:rotor_inertia value="0.000365"/>
      <drake:gear_ratio value="16"/>
    </actuator>
    <joint name="right_knee"/>
  </transmission>
  <link name="right_knee_spring">
    <inertial>
      <origin xyz="0.0836 0.0034 0" rpy="0 0 0"/>
      <mass value="0.186"/>
      <inertia ixx="5.215e-05" iyy="0.00041205" izz="0.0003669" ixy="6.87e-06" ixz="0" iyz="0"/>
    </inertial>
    <visual name="right_knee_spring_visual_0">
      <origin xyz="0.08 0.002 0" rpy="-0.0124973968 1.57079633 0.0124973968"/>
      <geometry><capsule radius="0.012" length="0.160049992"/></geometry>
      <material name="right_knee_spring_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_knee_spring_weld" type="fixed">
    <parent link="right_knee"/>
    <child link="right_knee_spring"/>
    <origin xyz="0.06068 0.08241 0" rpy="0 -0 0"/>
  </joint>
  <link name="right_shin">
    <inertial>
      <origin xyz="0.18338 0.001169 -0.0002123" rpy="0 0 0"/>
      <mass value="0.577"/>
      <inertia ixx="0.00035939" iyy="0.014728" izz="0.014707" ixy="-0.00020981" ixz="-2.266e-05" iyz="1.2e-07"/>
    </inertial>
    <visual name="right_shin_visual_0">
      <origin xyz="0.055 -0.005 0" rpy="0.0217254477 1.57079633 -0.0217254477"/>
      <geometry><capsule radius="0.04" length="0.230217289"/></geometry>
      <material name="right_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_shin_collision_0">
      <origin xyz="0.055 -0.005 0" rpy="0.0217254477 1.57079633 -0.0217254477"/>
      <geometry><capsule radius="0.04" length="0.230217289"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="right_shin_visual_1">
      <origin xyz="0.275 -0.0115 0" rpy="-0.0545445025 1.57079633 0.0545445025"/>
      <geometry><capsule radius="0.027" length="0.211255769"/></geometry>
      <material name="right_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_shin_collision_1">
      <origin xyz="0.275 -0.0115 0" rpy="-0.0545445025 1.57079633 0.0545445025"/>
      <geometry><capsule radius="0.027" length="0.211255769"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="right_shin_visual_2">
      <origin xyz="0.19488 0.0225 0" rpy="0.0467616354 1.57079633 -0.0467616354"/>
      <geometry><capsule radius="0.025" length="0.481865809"/></geometry>
      <material name="right_shin_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_shin_collision_2">
      <origin xyz="0.19488 0.0225 0" rpy="0.0467616354 1.57079633 -0.0467616354"/>
      <geometry><capsule radius="0.025" length="0.481865809"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="right_shin" type="revolute">
    <parent link="right_knee"/>
    <child link="right_shin"/>
    <origin xyz="0.06068 0.04741 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.34906585" upper="0.34906585" effort="0" velocity="100"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="right_tarsus">
    <inertial>
      <origin xyz="0.11046 -0.03058 0.00131" rpy="0 0 0"/>
      <mass value="0.782"/>
      <inertia ixx="0.00039238" iyy="0.013595" izz="0.013674" ixy="0.00023651" ixz="4.987e-05" iyz="4.82e-06"/>
    </inertial>
    <visual name="right_tarsus_visual_0">
      <origin xyz="0.12 -0.035295 -0.00046" rpy="0.0427462982 1.56661453 -6.9388939e-17"/>
      <geometry><capsule radius="0.028" length="0.220203076"/></geometry>
      <material name="right_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_tarsus_collision_0">
      <origin xyz="0.12 -0.035295 -0.00046" rpy="0.0427462982 1.56661453 -6.9388939e-17"/>
      <geometry><capsule radius="0.028" length="0.220203076"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="right_tarsus_visual_1">
      <origin xyz="0.124 -0.055 -0.00046" rpy="-0.176706261 1.56532019 -3.13638004e-15"/>
      <geometry><capsule radius="0.033" length="0.170660032"/></geometry>
      <material name="right_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_tarsus_collision_1">
      <origin xyz="0.124 -0.055 -0.00046" rpy="-0.176706261 1.56532019 -3.13638004e-15"/>
      <geometry><capsule radius="0.033" length="0.170660032"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <visual name="right_tarsus_visual_2">
      <origin xyz="0.319 -0.04 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.02" length="0.222"/></geometry>
      <material name="right_tarsus_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_tarsus_collision_2">
      <origin xyz="0.319 -0.04 0" rpy="0 1.57079633 0"/>
      <geometry><capsule radius="0.02" length="0.222"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="right_tarsus" type="revolute">
    <parent link="right_shin"/>
    <child link="right_tarsus"/>
    <origin xyz="0.43476 0.02 0" rpy="0 -0 3.84916985e-07"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.872664626" upper="2.96705973" effort="0" velocity="100"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="right_heel_spring">
    <inertial>
      <origin xyz="0.0957358317 -0.00196512391 0.000601366032" rpy="0 0 0"/>
      <mass value="0.20435"/>
      <inertia ixx="3.54099902e-05" iyy="0.000293788953" izz="0.000277761252" ixy="2.73201332e-05" ixz="-2.31219018e-06" iyz="7.23138672e-07"/>
    </inertial>
    <visual name="right_heel_spring_visual_0">
      <origin xyz="0.055 0.002 0" rpy="-0.0181738105 1.57079633 0.0181738105"/>
      <geometry><capsule radius="0.01" length="0.110072703"/></geometry>
      <material name="right_heel_spring_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_heel_spring" type="revolute">
    <parent link="right_tarsus"/>
    <child link="right_heel_spring"/>
    <origin xyz="-0.01269 -0.03059 -0.00092" rpy="0.0689426599 0.0369562171 2.72070936"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="0" velocity="100"/>
    <dynamics damping="0"/>
  </joint>
  <link name="right_foot_crank">
    <inertial>
      <origin xyz="0.0209448382 1.36030205e-05 0.0039923301" rpy="0 0 0"/>
      <mass value="0.1854"/>
      <inertia ixx="2.82791668e-05" iyy="0.000152074068" izz="0.000164476934" ixy="3.82894219e-08" ixz="-7.66985351e-06" iyz="1.55463565e-08"/>
    </inertial>
    <visual name="right_foot_crank_visual_0">
      <origin xyz="0.0275 0 0.003955" rpy="0 1.42795758 0"/>
      <geometry><capsule radius="0.012" length="0.0555658897"/></geometry>
      <material name="right_foot_crank_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
  </link>
  <joint name="right_foot_crank" type="revolute">
    <parent link="right_tarsus"/>
    <child link="right_foot_crank"/>
    <origin xyz="0.058 -0.034 -0.02275" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.44346095" upper="-0.523598776" effort="0" velocity="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.0190275849 0.0213883501 -0.00410827355" rpy="0 0 0"/>
      <mass value="0.2091"/>
      <inertia ixx="0.000203014269" iyy="0.00028529046" izz="0.000460038444" ixy="0.000164113219" ixz="3.07013976e-05" iyz="-1.32696868e-05"/>
    </inertial>
    <visual name="right_foot_visual_0">
      <origin xyz="0.0084625 0.041199 0" rpy="-0.349066031 -1.57079633 -0.349066031"/>
      <geometry><capsule radius="0.02" length="0.159999904"/></geometry>
      <material name="right_foot_color"><color rgba="0.25 0.3 0.4 1"/></material>
    </visual>
    <collision name="right_foot_leg_contact_0">
      <origin xyz="0.0084625 0.041199 0" rpy="-0.349066031 -1.57079633 -0.349066031"/>
      <geometry><capsule radius="0.02" length="0.159999904"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.0"/>
        <drake:mu_static value="0.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_contact_0">
      <origin xyz="0.069746 -0.010224 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_contact_1">
      <origin xyz="0.069746 -0.010224 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_contact_2">
      <origin xyz="-0.052821 0.092622 0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="right_foot_contact_3">
      <origin xyz="-0.052821 0.092622 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="right_foot" type="revolute">
    <parent link="right_tarsus"/>
    <child link="right_foot"/>
    <origin xyz="0.408 -0.04 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.44346095" upper="-0.523598776" effort="45" velocity="11.5191731"/>
    <dynamics damping="1"/>
  </joint>
  <transmission type="SimpleTransmission" name="right_foot_transmission">
    <actuator name="right_foot_motor">
      <drake:rotor_inertia value="4.9e-06"/>
      <drake:gear_ratio value="50"/>
    </actuator>
    <joint name="right_foot"/>
  </transmission>
</robot>
