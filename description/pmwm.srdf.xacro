<?xml version="1.0"?>
<!--
  Semantic description of the PMWM: the actuated group, named reference configurations and the
  collision pairs that touch by design. Takes the same xacro args as pmwm.urdf.xacro (only
  l_min and stroke are used here).

  Reference configurations give the six actuated coordinates only (the independent coordinates
  of the closed chain); pmwm_pin closes the loops to complete them:
  - q0:   legs at mid-stroke, wrist (roll, pitch, roll) = (0, 45°, 0): the paper's initial
          configuration; the tool is at the working orientation R06 = Ry(45°).
  - home: legs at mid-stroke, wrist all zero: the WM perpendicular to the platform, the
          configuration the paper calls singular.
-->
<robot name="pmwm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="l_min" default="0.9"/>
  <xacro:arg name="stroke" default="0.8"/>
  <xacro:property name="l_mid" value="${float($(arg l_min)) + 0.5 * float($(arg stroke))}"/>

  <group name="actuated">
    <joint name="leg1_slide"/>
    <joint name="leg2_slide"/>
    <joint name="leg3_slide"/>
    <joint name="wrist_roll"/>
    <joint name="wrist_pitch"/>
    <joint name="tool_roll"/>
  </group>

  <xacro:macro name="state" params="name pitch">
    <group_state name="${name}" group="actuated">
      <joint name="leg1_slide" value="${l_mid}"/>
      <joint name="leg2_slide" value="${l_mid}"/>
      <joint name="leg3_slide" value="${l_mid}"/>
      <joint name="wrist_roll" value="0"/>
      <joint name="wrist_pitch" value="${pitch}"/>
      <joint name="tool_roll" value="0"/>
    </group_state>
  </xacro:macro>
  <xacro:state name="q0" pitch="${radians(45)}"/>
  <xacro:state name="home" pitch="0"/>

  <xacro:macro name="leg_pairs" params="i">
    <disable_collisions link1="base_link" link2="leg${i}_housing" reason="Adjacent"/>
    <disable_collisions link1="leg${i}_housing" link2="leg${i}_rod" reason="Adjacent"/>
    <disable_collisions link1="leg${i}_rod" link2="platform" reason="LoopClosure"/>
  </xacro:macro>
  <xacro:leg_pairs i="1"/>
  <xacro:leg_pairs i="2"/>
  <xacro:leg_pairs i="3"/>
  <disable_collisions link1="base_link" link2="central_tube" reason="Adjacent"/>
  <disable_collisions link1="central_tube" link2="platform" reason="Adjacent"/>
  <disable_collisions link1="central_tube" link2="central_rod" reason="Adjacent"/>
  <disable_collisions link1="platform" link2="wrist_roll_link" reason="Adjacent"/>
  <disable_collisions link1="central_rod" link2="wrist_roll_link" reason="Adjacent"/>
  <disable_collisions link1="wrist_roll_link" link2="spindle" reason="Adjacent"/>
</robot>
