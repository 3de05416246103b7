<?xml version="1.0"?>
<!--
  PMWM machining robot: a Tricept-like parallel mechanism (three S-P-U actuated legs and a
  passive U-P central axis) carrying a roll-pitch-roll spherical wrist.

  Frames, joint names, zero positions and signs follow docs/conventions.md of pmwm_pin.
  SI units throughout: m, rad, kg, kg m^2.

  `base_link` is frame {0}: origin at the centre of the central axis' universal joint, z0 down
  toward the work, x0 toward B1. The world frame {W} is a fixed child with 0M_W = Ry(mount_tilt)
  (so R_W0 = Ry(-mount_tilt)); gravity is +9.81 m/s^2 along z_W.
  The root link is `ground`, at O0 with z up (z_ground = -z_W, x_ground = x_W): a tool that puts
  gravity at -9.81 m/s^2 along its root's z (Pinocchio's buildModelFromUrdf, MuJoCo, Gepetto's
  loader) gets it right with no setting. pmwm_pin itself works in {0}: it drops `ground` and
  takes gravity from `world`.

  The three loops are declared by <loop_closure> elements below (one per leg): the frame after
  leg{i}_uy (`leg{i}_end`) coincides in 6D with the platform-fixed frame `platform_p{i}`.
  xacro passes these elements through; urdfdom, Pinocchio and yourdfpy ignore them;
  pmwm_pin reads them to build the constraint models.

  Defaults are design case II (Table I of the paper).
-->
<robot name="pmwm" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- ===== design parameters (xacro args; SI) ===== -->
  <xacro:arg name="r_B" default="0.5"/>
  <xacro:arg name="r_P" default="0.25"/>
  <xacro:arg name="l_min" default="0.9"/>
  <xacro:arg name="stroke" default="0.8"/>
  <xacro:arg name="d4" default="0.1"/>
  <xacro:arg name="d5" default="0.2"/>
  <xacro:arg name="d6" default="0.25"/>
  <xacro:arg name="mount_tilt" default="0.7853981633974483"/>
  <xacro:arg name="spherical_lower" default="-0.4363323129985824"/>
  <xacro:arg name="spherical_upper" default="0.4363323129985824"/>
  <xacro:arg name="universal_lower" default="-0.3490658503988659"/>
  <xacro:arg name="universal_upper" default="0.3490658503988659"/>
  <xacro:arg name="central_u_lower" default="-0.4363323129985824"/>
  <xacro:arg name="central_u_upper" default="0.4363323129985824"/>
  <xacro:arg name="central_slide_lower" default="0.2"/>
  <xacro:arg name="central_slide_upper" default="2.6"/>
  <xacro:arg name="wrist_roll_lower" default="-3.141592653589793"/>
  <xacro:arg name="wrist_roll_upper" default="3.141592653589793"/>
  <xacro:arg name="wrist_pitch_lower" default="-1.5707963267948966"/>
  <xacro:arg name="wrist_pitch_upper" default="1.5707963267948966"/>
  <xacro:arg name="tool_roll_lower" default="-3.141592653589793"/>
  <xacro:arg name="tool_roll_upper" default="3.141592653589793"/>
  <xacro:arg name="m_housing" default="12.0"/>
  <xacro:arg name="m_rod" default="6.0"/>
  <xacro:arg name="m_joint" default="0.8"/>
  <xacro:arg name="m_central_tube" default="15.0"/>
  <xacro:arg name="m_central_rod" default="8.0"/>
  <xacro:arg name="m_platform" default="25.0"/>
  <xacro:arg name="m_wrist_roll" default="8.0"/>
  <xacro:arg name="m_wrist_pitch" default="5.0"/>
  <xacro:arg name="m_spindle" default="12.0"/>
  <!-- drive trains (see pmwm_pin.drives): ball-screw lead [m/rev], gear ratios, efficiencies -->
  <xacro:arg name="leg_screw_lead" default="0.01"/>
  <xacro:arg name="leg_gear_ratio" default="2.0"/>
  <xacro:arg name="leg_efficiency" default="0.9"/>
  <xacro:arg name="wrist_gear_ratio" default="100.0"/>
  <xacro:arg name="wrist_efficiency" default="0.85"/>
  <!-- acceleration limits of the actuated joints [m/s^2, rad/s^2]: URDF has no element for
       them; pmwm_pin's path timing (pmwm nc) uses them beside <limit velocity> -->
  <xacro:arg name="leg_accel_limit" default="5.0"/>
  <xacro:arg name="wrist_accel_limit" default="20.0"/>
  <!-- motors [kg m^2, N m]: rotor inertias and peak torques; pmwm_pin's simulation and the
       MJCF (joint armature, actuator force ranges) use them -->
  <xacro:arg name="leg_rotor_inertia" default="0.00015"/>
  <xacro:arg name="wrist_rotor_inertia" default="2e-05"/>
  <xacro:arg name="leg_motor_torque" default="20.0"/>
  <xacro:arg name="wrist_motor_torque" default="6.0"/>
  <!-- where the meshes are; by default the absolute path of meshes/ beside this file -->
  <!-- A built machine's geometry (pmwm calibrate): per-leg joint centres "x y z" [m], B_i in
       {0} and P_i in {3} ("nominal": r_B and r_P on the circle), leg length offsets (true
       length = encoder + offset: the slide's q is then the encoder reading and the universal
       joint sits the offset beyond it) and the wrist joints' zeros (true angle = encoder +
       zero: the joint's origin turned by it). -->
  <xacro:arg name="leg1_base" default="nominal"/>
  <xacro:arg name="leg2_base" default="nominal"/>
  <xacro:arg name="leg3_base" default="nominal"/>
  <xacro:arg name="leg1_platform" default="nominal"/>
  <xacro:arg name="leg2_platform" default="nominal"/>
  <xacro:arg name="leg3_platform" default="nominal"/>
  <xacro:arg name="leg1_length_offset" default="0"/>
  <xacro:arg name="leg2_length_offset" default="0"/>
  <xacro:arg name="leg3_length_offset" default="0"/>
  <xacro:arg name="wrist_roll_zero" default="0"/>
  <xacro:arg name="wrist_pitch_zero" default="0"/>
  <xacro:arg name="tool_roll_zero" default="0"/>
  <xacro:arg name="mesh_dir" default="${xacro.abs_filename('meshes')}"/>

  <xacro:property name="r_B" value="${float($(arg r_B))}"/>
  <xacro:property name="r_P" value="${float($(arg r_P))}"/>
  <xacro:property name="l_min" value="${float($(arg l_min))}"/>
  <xacro:property name="stroke" value="${float($(arg stroke))}"/>
  <xacro:property name="l_max" value="${l_min + stroke}"/>
  <xacro:property name="d4" value="${float($(arg d4))}"/>
  <xacro:property name="d5" value="${float($(arg d5))}"/>
  <xacro:property name="d6" value="${float($(arg d6))}"/>
  <xacro:property name="mesh_dir" value="$(arg mesh_dir)"/>

  <!-- ===== derived dimensions (scale with the design) ===== -->
  <xacro:property name="r_housing" value="${0.08 * r_B}"/>   <!-- actuator tube radius -->
  <xacro:property name="r_rod" value="${0.6 * r_housing}"/>  <!-- piston rod radius -->
  <xacro:property name="s_housing0" value="0.06"/>           <!-- tube start from B_i -->
  <xacro:property name="L_housing" value="${l_min - 0.08}"/> <!-- tube end from B_i -->
  <xacro:property name="s_rod1" value="0.05"/>               <!-- rod end short of P_i -->
  <xacro:property name="L_rod" value="${l_min - 0.12}"/>     <!-- rod length back from P_i -->
  <xacro:property name="r_ctube" value="${0.1 * r_B}"/>
  <xacro:property name="r_crod" value="${0.6 * r_ctube}"/>
  <xacro:property name="s_ctube0" value="0.08"/>
  <xacro:property name="L_ctube" value="${0.75 * l_min}"/>
  <xacro:property name="L_crod" value="${0.75 * l_min}"/>
  <xacro:property name="R_base" value="${r_B / 0.87}"/>      <!-- base plate circumradius -->
  <xacro:property name="t_base" value="0.04"/>
  <xacro:property name="z_base" value="-0.03"/>              <!-- plate bottom, above B_i -->
  <xacro:property name="t_plat" value="0.04"/>
  <xacro:property name="r_wrist" value="0.07"/>
  <xacro:property name="z_wrist0" value="${-d4 + t_plat / 2}"/>     <!-- in the O4 frame -->
  <xacro:property name="L_wrist" value="${(d5 - z_wrist0) / 0.8}"/> <!-- fork axis at O5 -->
  <xacro:property name="r_spindle" value="0.06"/>
  <xacro:property name="r_joint" value="0.03"/>              <!-- small joint bodies -->

  <!-- ===== materials ===== -->
  <material name="base_grey"><color rgba="0.35 0.37 0.40 1"/></material>
  <material name="housing_blue"><color rgba="0.12 0.32 0.70 1"/></material>
  <material name="rod_steel"><color rgba="0.78 0.80 0.82 1"/></material>
  <material name="central_orange"><color rgba="0.90 0.45 0.10 1"/></material>
  <material name="platform_green"><color rgba="0.20 0.60 0.30 1"/></material>
  <material name="wrist_yellow"><color rgba="0.95 0.78 0.15 1"/></material>
  <material name="spindle_red"><color rgba="0.80 0.15 0.15 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <!-- ===== helpers ===== -->
  <!-- Solid cylinder along z from z0 to z1 (frame of the link); inertia about its centroid. -->
  <xacro:macro name="cylinder_inertial" params="m r z0 z1">
    <xacro:property name="h" value="${z1 - z0}"/>
    <inertial>
      <origin xyz="0 0 ${0.5 * (z0 + z1)}" rpy="0 0 0"/>
      <mass value="${m}"/>
      <inertia ixx="${m * (3 * r * r + h * h) / 12}" ixy="0" ixz="0"
               iyy="${m * (3 * r * r + h * h) / 12}" iyz="0" izz="${m * r * r / 2}"/>
    </inertial>
  </xacro:macro>
  <!-- Solid sphere at the link origin (joint crosses and yokes). -->
  <xacro:macro name="sphere_inertial" params="m r">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="${m}"/>
      <inertia ixx="${0.4 * m * r * r}" ixy="0" ixz="0" iyy="${0.4 * m * r * r}" iyz="0"
               izz="${0.4 * m * r * r}"/>
    </inertial>
  </xacro:macro>
  <!-- Capsule collision along z covering [z0, z1] (cylinder part shortened by 2 r). -->
  <xacro:macro name="capsule_collision" params="name r z0 z1">
    <collision name="${name}">
      <origin xyz="0 0 ${0.5 * (z0 + z1)}" rpy="0 0 0"/>
      <geometry><cylinder radius="${r}" length="${z1 - z0 - 2 * r}"/></geometry>
    </collision>
  </xacro:macro>
  <xacro:macro name="joint_body" params="name">
    <link name="${name}">
      <visual>
        <geometry><sphere radius="${r_joint}"/></geometry>
        <material name="joint_dark"/>
      </visual>
      <xacro:sphere_inertial m="$(arg m_joint)" r="${r_joint}"/>
    </link>
  </xacro:macro>

  <!-- ===== ground (root, z up), base {0} and world {W} ===== -->
  <link name="ground"/>
  <joint name="ground_mount" type="fixed">
    <parent link="ground"/>
    <child link="base_link"/>
    <!-- groundM0 = Rx(pi) Ry(-mount_tilt) = Ry(mount_tilt) Rx(pi) -->
    <origin xyz="0 0 0" rpy="${pi} $(arg mount_tilt) 0"/>
  </joint>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 ${z_base}" rpy="0 0 0"/>
      <geometry><mesh filename="${mesh_dir}/base_plate.stl" scale="${R_base} ${R_base} ${t_base}"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_plate">
      <origin xyz="0 0 ${z_base - t_base / 2}" rpy="0 0 0"/>
      <geometry><cylinder radius="${R_base}" length="${t_base}"/></geometry>
    </collision>
  </link>
  <link name="world"/>
  <joint name="world_mount" type="fixed">
    <parent link="base_link"/>
    <child link="world"/>
    <origin xyz="0 0 0" rpy="0 $(arg mount_tilt) 0"/>
  </joint>

  <!-- ===== one S-P-U leg ===== -->
  <xacro:macro name="leg" params="i phi base platform offset">
    <!-- spherical joint at B_i as three revolutes, intrinsic X-Y-Z, mount frame Rz(phi) -->
    <joint name="leg${i}_sx" type="revolute">
      <parent link="base_link"/>
      <child link="leg${i}_sphere_x"/>
      <xacro:if value="${base == 'nominal'}">
        <origin xyz="${r_B * cos(phi)} ${r_B * sin(phi)} 0" rpy="0 0 ${phi}"/>
      </xacro:if>
      <xacro:unless value="${base == 'nominal'}"><origin xyz="${base}" rpy="0 0 ${phi}"/></xacro:unless>
      <axis xyz="1 0 0"/>
      <limit lower="$(arg spherical_lower)" upper="$(arg spherical_upper)" effort="0" velocity="2.0"/>
    </joint>
    <xacro:joint_body name="leg${i}_sphere_x"/>
    <joint name="leg${i}_sy" type="revolute">
      <parent link="leg${i}_sphere_x"/>
      <child link="leg${i}_sphere_y"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="$(arg spherical_lower)" upper="$(arg spherical_upper)" effort="0" velocity="2.0"/>
    </joint>
    <xacro:joint_body name="leg${i}_sphere_y"/>
    <joint name="leg${i}_sz" type="revolute">
      <parent link="leg${i}_sphere_y"/>
      <child link="leg${i}_housing"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="$(arg spherical_lower)" upper="$(arg spherical_upper)" effort="0" velocity="2.0"/>
    </joint>
    <link name="leg${i}_housing">
      <visual>
        <geometry><mesh filename="${mesh_dir}/actuator_housing.stl" scale="${r_housing} ${r_housing} ${L_housing}"/></geometry>
        <material name="housing_blue"/>
      </visual>
      <xacro:capsule_collision name="leg${i}_housing" r="${r_housing}" z0="${s_housing0}" z1="${L_housing}"/>
      <xacro:cylinder_inertial m="$(arg m_housing)" r="${r_housing}" z0="${s_housing0}" z1="${L_housing}"/>
      <collision_checking><capsule name="leg${i}_housing"/></collision_checking>
    </link>
    <!-- actuated prismatic joint: q = leg length |B_i P_i| -->
    <joint name="leg${i}_slide" type="prismatic">
      <parent link="leg${i}_housing"/>
      <child link="leg${i}_rod"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${l_min}" upper="${l_max}" effort="20000" velocity="0.5"/>
    </joint>
    <link name="leg${i}_rod">
      <visual>
        <geometry><mesh filename="${mesh_dir}/actuator_rod.stl" scale="${r_rod} ${r_rod} ${L_rod}"/></geometry>
        <material name="rod_steel"/>
      </visual>
      <xacro:capsule_collision name="leg${i}_rod" r="${r_rod}" z0="${-L_rod}" z1="${-s_rod1}"/>
      <xacro:cylinder_inertial m="$(arg m_rod)" r="${r_rod}" z0="${-L_rod}" z1="0"/>
      <collision_checking><capsule name="leg${i}_rod"/></collision_checking>
    </link>
    <!-- universal joint at P_i, intrinsic X-Y -->
    <joint name="leg${i}_ux" type="revolute">
      <parent link="leg${i}_rod"/>
      <child link="leg${i}_cross"/>
      <origin xyz="0 0 ${offset}" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit lower="$(arg universal_lower)" upper="$(arg universal_upper)" effort="0" velocity="2.0"/>
    </joint>
    <xacro:joint_body name="leg${i}_cross"/>
    <joint name="leg${i}_uy" type="revolute">
      <parent link="leg${i}_cross"/>
      <child link="leg${i}_end"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="$(arg universal_lower)" upper="$(arg universal_upper)" effort="0" velocity="2.0"/>
    </joint>
    <xacro:joint_body name="leg${i}_end"/>
    <!-- platform-fixed closure frame at P_i, orientation R03 Rz(phi) -->
    <joint name="platform_p${i}_mount" type="fixed">
      <parent link="platform"/>
      <child link="platform_p${i}"/>
      <xacro:if value="${platform == 'nominal'}">
        <origin xyz="${r_P * cos(phi)} ${r_P * sin(phi)} 0" rpy="0 0 ${phi}"/>
      </xacro:if>
      <xacro:unless value="${platform == 'nominal'}"><origin xyz="${platform}" rpy="0 0 ${phi}"/></xacro:unless>
    </joint>
    <link name="platform_p${i}"/>
    <loop_closure name="leg${i}_loop" type="6D" frame1="leg${i}_end" frame2="platform_p${i}"/>
  </xacro:macro>

  <xacro:leg i="1" phi="0" base="$(arg leg1_base)" platform="$(arg leg1_platform)"
             offset="$(arg leg1_length_offset)"/>
  <xacro:leg i="2" phi="${2 * pi / 3}" base="$(arg leg2_base)" platform="$(arg leg2_platform)"
             offset="$(arg leg2_length_offset)"/>
  <xacro:leg i="3" phi="${4 * pi / 3}" base="$(arg leg3_base)" platform="$(arg leg3_platform)"
             offset="$(arg leg3_length_offset)"/>

  <!-- ===== central axis: U (x then rotated y) at O0, then P along the rotated z ===== -->
  <joint name="central_ux" type="revolute">
    <parent link="base_link"/>
    <child link="central_cross"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="$(arg central_u_lower)" upper="$(arg central_u_upper)" effort="0" velocity="2.0"/>
  </joint>
  <xacro:joint_body name="central_cross"/>
  <joint name="central_uy" type="revolute">
    <parent link="central_cross"/>
    <child link="central_tube"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="$(arg central_u_lower)" upper="$(arg central_u_upper)" effort="0" velocity="2.0"/>
  </joint>
  <link name="central_tube">
    <visual>
      <geometry><mesh filename="${mesh_dir}/central_tube.stl" scale="${r_ctube} ${r_ctube} ${L_ctube}"/></geometry>
      <material name="central_orange"/>
    </visual>
    <xacro:capsule_collision name="central_tube" r="${r_ctube}" z0="${s_ctube0}" z1="${L_ctube}"/>
    <xacro:cylinder_inertial m="$(arg m_central_tube)" r="${r_ctube}" z0="0" z1="${L_ctube}"/>
    <collision_checking><capsule name="central_tube"/></collision_checking>
  </link>
  <!-- passive prismatic joint: q = theta3 = |O0 O3| -->
  <joint name="central_slide" type="prismatic">
    <parent link="central_tube"/>
    <child link="platform"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="$(arg central_slide_lower)" upper="$(arg central_slide_upper)" effort="0" velocity="0.5"/>
  </joint>

  <!-- ===== platform {3} ===== -->
  <link name="platform">
    <visual>
      <geometry><mesh filename="${mesh_dir}/platform.stl" scale="${r_P} ${r_P} ${t_plat}"/></geometry>
      <material name="platform_green"/>
    </visual>
    <collision name="platform">
      <geometry><cylinder radius="${1.1 * r_P}" length="${t_plat}"/></geometry>
    </collision>
    <xacro:cylinder_inertial m="$(arg m_platform)" r="${r_P}" z0="${-t_plat / 2}" z1="${t_plat / 2}"/>
  </link>
  <joint name="central_rod_mount" type="fixed">
    <parent link="platform"/>
    <child link="central_rod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="central_rod">
    <visual>
      <geometry><mesh filename="${mesh_dir}/central_rod.stl" scale="${r_crod} ${r_crod} ${L_crod}"/></geometry>
      <material name="rod_steel"/>
    </visual>
    <xacro:capsule_collision name="central_rod" r="${r_crod}" z0="${-L_crod}" z1="${-t_plat / 2}"/>
    <xacro:cylinder_inertial m="$(arg m_central_rod)" r="${r_crod}" z0="${-L_crod}" z1="0"/>
    <collision_checking><capsule name="central_rod"/></collision_checking>
  </link>

  <!-- ===== roll-pitch-roll wrist ===== -->
  <joint name="wrist_roll" type="revolute">
    <parent link="platform"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0 0 ${d4}" rpy="0 0 $(arg wrist_roll_zero)"/>
    <axis xyz="0 0 1"/>
    <limit lower="$(arg wrist_roll_lower)" upper="$(arg wrist_roll_upper)" effort="500" velocity="3.0"/>
  </joint>
  <link name="wrist_roll_link">
    <visual>
      <origin xyz="0 0 ${z_wrist0}" rpy="0 0 0"/>
      <geometry><mesh filename="${mesh_dir}/wrist_roll.stl" scale="${r_wrist} ${r_wrist} ${L_wrist}"/></geometry>
      <material name="wrist_yellow"/>
    </visual>
    <collision name="wrist_roll">
      <origin xyz="0 0 ${z_wrist0 + 0.3 * L_wrist}" rpy="0 0 0"/>
      <geometry><cylinder radius="${r_wrist}" length="${0.6 * L_wrist}"/></geometry>
    </collision>
    <xacro:cylinder_inertial m="$(arg m_wrist_roll)" r="${r_wrist}" z0="${z_wrist0}" z1="${z_wrist0 + L_wrist}"/>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_roll_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0 0 ${d5}" rpy="0 $(arg wrist_pitch_zero) 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="$(arg wrist_pitch_lower)" upper="$(arg wrist_pitch_upper)" effort="500" velocity="3.0"/>
  </joint>
  <link name="wrist_pitch_link">
    <visual>
      <geometry><mesh filename="${mesh_dir}/wrist_pitch.stl" scale="${r_wrist} ${r_wrist} ${r_wrist}"/></geometry>
      <material name="wrist_yellow"/>
    </visual>
    <xacro:cylinder_inertial m="$(arg m_wrist_pitch)" r="${0.8 * r_wrist}" z0="${-0.4 * r_wrist}" z1="${0.4 * r_wrist}"/>
  </link>
  <joint name="tool_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="spindle"/>
    <origin xyz="0 0 0" rpy="0 0 $(arg tool_roll_zero)"/>
    <axis xyz="0 0 1"/>
    <limit lower="$(arg tool_roll_lower)" upper="$(arg tool_roll_upper)" effort="200" velocity="6.0"/>
  </joint>
  <link name="spindle">
    <visual>
      <geometry><mesh filename="${mesh_dir}/spindle.stl" scale="${r_spindle} ${r_spindle} ${d6}"/></geometry>
      <material name="spindle_red"/>
    </visual>
    <collision name="spindle">
      <origin xyz="0 0 ${0.5 * (1.3 * r_wrist + 0.55 * d6)}" rpy="0 0 0"/>
      <geometry><cylinder radius="${r_spindle}" length="${0.55 * d6 - 1.3 * r_wrist}"/></geometry>
    </collision>
    <collision name="tool_bit">
      <origin xyz="0 0 ${0.5 * (0.55 + 1.0) * d6}" rpy="0 0 0"/>
      <geometry><cylinder radius="${0.25 * r_spindle}" length="${0.45 * d6}"/></geometry>
    </collision>
    <xacro:cylinder_inertial m="$(arg m_spindle)" r="${r_spindle}" z0="0" z1="${0.55 * d6}"/>
  </link>
  <!-- tool centre point (TCP), O6 = O5 + d6 z6 -->
  <joint name="tool_mount" type="fixed">
    <parent link="spindle"/>
    <child link="tool"/>
    <origin xyz="0 0 ${d6}" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>

  <!-- Transmissions of the six actuated joints. mechanicalReduction is motor angle per joint
       unit: 2 pi i / lead [rad/m] for a leg (ball screw behind a gearbox), i for a wrist
       joint. Efficiencies are not part of URDF; pmwm_pin.drives applies them. -->
  <xacro:macro name="transmission" params="joint reduction">
    <transmission name="${joint}_transmission">
      <type>transmission_interface/SimpleTransmission</type>
      <joint name="${joint}">
        <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      </joint>
      <actuator name="${joint}_motor">
        <mechanicalReduction>${reduction}</mechanicalReduction>
      </actuator>
    </transmission>
  </xacro:macro>
  <xacro:property name="leg_reduction"
                  value="${2 * pi * $(arg leg_gear_ratio) / $(arg leg_screw_lead)}"/>
  <xacro:transmission joint="leg1_slide" reduction="${leg_reduction}"/>
  <xacro:transmission joint="leg2_slide" reduction="${leg_reduction}"/>
  <xacro:transmission joint="leg3_slide" reduction="${leg_reduction}"/>
  <xacro:transmission joint="wrist_roll" reduction="$(arg wrist_gear_ratio)"/>
  <xacro:transmission joint="wrist_pitch" reduction="$(arg wrist_gear_ratio)"/>
  <xacro:transmission joint="tool_roll" reduction="$(arg wrist_gear_ratio)"/>
</robot>
