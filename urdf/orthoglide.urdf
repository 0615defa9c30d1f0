<?xml version="1.0"?>
<robot name="orthoglide">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="steel"><color rgba="0.35 0.4 0.5 1"/></material>
  <material name="red"><color rgba="0.85 0.2 0.2 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="blue"><color rgba="0.2 0.35 0.85 1"/></material>
  <material name="gold"><color rgba="0.9 0.7 0.2 1"/></material>
  <link name="world"></link>
  <link name="x_rail"><visual><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry><material name="steel"/></visual><collision><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry></collision></link>
  <joint name="x_rail_fixed" type="fixed"><origin xyz="0.32125000000000004 0 0" rpy="0 0 0"/><parent link="world"/><child link="x_rail"/></joint>
  <link name="x_carriage"><inertial><origin xyz="0.035 0 0" rpy="0 0 0"/><mass value="0.3375000000000001"/><inertia ixx="0.00014062500000000004" iyy="0.00014062500000000004" izz="0.00014062500000000004" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry><material name="red"/></visual><collision><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <joint name="x_actuator" type="prismatic"><origin xyz="0.34125000000000005 0 0" rpy="0 0 0"/><parent link="world"/><child link="x_carriage"/><axis xyz="1.0 0 0"/><limit lower="-0.1" upper="0.06" effort="200.0" velocity="1.2"/></joint>
  <link name="x_proximal"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="x_carriage_revolute" type="revolute"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="x_carriage"/><child link="x_proximal"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="x_bar1"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="x_pa1" type="revolute"><origin xyz="0 0 0.04" rpy="0 0 0"/><parent link="x_proximal"/><child link="x_bar1"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="x_distal"><inertial><origin xyz="0 0 -0.04" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="x_pa2" type="revolute"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="x_bar1"/><child link="x_distal"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="x_bar2"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="x_pa3" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="x_proximal"/><child link="x_bar2"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="x_platform_side"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01017876019763093"/><inertia ixx="3.766141273123444e-07" iyy="3.766141273123444e-07" izz="5.089380098815465e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry></collision></link>
  <joint name="x_platform_revolute" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="x_distal"/><child link="x_platform_side"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="x_B"></link>
  <joint name="x_B_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="x_proximal"/><child link="x_B"/></joint>
  <link name="x_C"></link>
  <joint name="x_C_fixed" type="fixed"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="x_distal"/><child link="x_C"/></joint>
  <link name="x_bar1_mid"></link>
  <joint name="x_bar1_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="x_bar1"/><child link="x_bar1_mid"/></joint>
  <link name="x_bar2_mid"></link>
  <joint name="x_bar2_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="x_bar2"/><child link="x_bar2_mid"/></joint>
  <link name="x_bar2_end"></link>
  <joint name="x_bar2_end_fixed" type="fixed"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="x_bar2"/><child link="x_bar2_end"/></joint>
  <link name="x_pa4"></link>
  <joint name="x_pa4_fixed" type="fixed"><origin xyz="0 0 -0.08" rpy="0 0 0"/><parent link="x_distal"/><child link="x_pa4"/></joint>
  <link name="platform"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.24603749999999996"/><inertia ixx="8.303765624999998e-05" iyy="8.303765624999998e-05" izz="8.303765624999998e-05" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 0.045"/></geometry><material name="gold"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 0.045"/></geometry></collision></link>
  <joint name="platform_fixed" type="fixed"><origin xyz="-0.031 0 0" rpy="0 0 0"/><parent link="x_platform_side"/><child link="platform"/></joint>
  <link name="tcp"></link>
  <joint name="tcp_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="platform"/><child link="tcp"/></joint>
  <link name="platform_mount_y"></link>
  <joint name="platform_mount_y_fixed" type="fixed"><origin xyz="0 0.031 0" rpy="1.5707963267948966 0 1.5707963267948966"/><parent link="platform"/><child link="platform_mount_y"/></joint>
  <link name="platform_mount_z"></link>
  <joint name="platform_mount_z_fixed" type="fixed"><origin xyz="0 0 0.031" rpy="-1.5707963267948966 -1.5707963267948966 0"/><parent link="platform"/><child link="platform_mount_z"/></joint>
  <link name="y_rail"><visual><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry><material name="steel"/></visual><collision><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry></collision></link>
  <joint name="y_rail_fixed" type="fixed"><origin xyz="0 0.32125000000000004 0" rpy="1.5707963267948966 0 1.5707963267948966"/><parent link="world"/><child link="y_rail"/></joint>
  <link name="y_carriage"><inertial><origin xyz="0.035 0 0" rpy="0 0 0"/><mass value="0.3375000000000001"/><inertia ixx="0.00014062500000000004" iyy="0.00014062500000000004" izz="0.00014062500000000004" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry><material name="green"/></visual><collision><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <joint name="y_actuator" type="prismatic"><origin xyz="0 0.34125000000000005 0" rpy="1.5707963267948966 0 1.5707963267948966"/><parent link="world"/><child link="y_carriage"/><axis xyz="1.0 0 0"/><limit lower="-0.1" upper="0.06" effort="200.0" velocity="1.2"/></joint>
  <link name="y_proximal"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="y_carriage_revolute" type="revolute"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="y_carriage"/><child link="y_proximal"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="y_bar1"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="y_pa1" type="revolute"><origin xyz="0 0 0.04" rpy="0 0 0"/><parent link="y_proximal"/><child link="y_bar1"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="y_distal"><inertial><origin xyz="0 0 -0.04" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="y_pa2" type="revolute"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="y_bar1"/><child link="y_distal"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="y_bar2"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="y_pa3" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="y_proximal"/><child link="y_bar2"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="y_platform_side"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01017876019763093"/><inertia ixx="3.766141273123444e-07" iyy="3.766141273123444e-07" izz="5.089380098815465e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry></collision></link>
  <joint name="y_platform_revolute" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="y_distal"/><child link="y_platform_side"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="y_B"></link>
  <joint name="y_B_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="y_proximal"/><child link="y_B"/></joint>
  <link name="y_C"></link>
  <joint name="y_C_fixed" type="fixed"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="y_distal"/><child link="y_C"/></joint>
  <link name="y_bar1_mid"></link>
  <joint name="y_bar1_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="y_bar1"/><child link="y_bar1_mid"/></joint>
  <link name="y_bar2_mid"></link>
  <joint name="y_bar2_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="y_bar2"/><child link="y_bar2_mid"/></joint>
  <link name="y_bar2_end"></link>
  <joint name="y_bar2_end_fixed" type="fixed"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="y_bar2"/><child link="y_bar2_end"/></joint>
  <link name="y_pa4"></link>
  <joint name="y_pa4_fixed" type="fixed"><origin xyz="0 0 -0.08" rpy="0 0 0"/><parent link="y_distal"/><child link="y_pa4"/></joint>
  <link name="y_mount"></link>
  <joint name="y_mount_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="y_platform_side"/><child link="y_mount"/></joint>
  <link name="z_rail"><visual><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry><material name="steel"/></visual><collision><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.004" length="0.3"/></geometry></collision></link>
  <joint name="z_rail_fixed" type="fixed"><origin xyz="0 0 0.32125000000000004" rpy="-1.5707963267948966 -1.5707963267948966 0"/><parent link="world"/><child link="z_rail"/></joint>
  <link name="z_carriage"><inertial><origin xyz="0.035 0 0" rpy="0 0 0"/><mass value="0.3375000000000001"/><inertia ixx="0.00014062500000000004" iyy="0.00014062500000000004" izz="0.00014062500000000004" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry><material name="blue"/></visual><collision><origin xyz="0.035 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <joint name="z_actuator" type="prismatic"><origin xyz="0 0 0.34125000000000005" rpy="-1.5707963267948966 -1.5707963267948966 0"/><parent link="world"/><child link="z_carriage"/><axis xyz="1.0 0 0"/><limit lower="-0.1" upper="0.06" effort="200.0" velocity="1.2"/></joint>
  <link name="z_proximal"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="z_carriage_revolute" type="revolute"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="z_carriage"/><child link="z_proximal"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="z_bar1"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="z_pa1" type="revolute"><origin xyz="0 0 0.04" rpy="0 0 0"/><parent link="z_proximal"/><child link="z_bar1"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="z_distal"><inertial><origin xyz="0 0 -0.04" rpy="0 0 0"/><mass value="0.031104000000000003"/><inertia ixx="1.6962048000000003e-05" iyy="1.6962048e-05" izz="7.464960000000001e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><box size="0.012 0.012 0.08"/></geometry></collision></link>
  <joint name="z_pa2" type="revolute"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="z_bar1"/><child link="z_distal"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="z_bar2"><inertial><origin xyz="-0.155125 0 0" rpy="0 0 0"/><mass value="0.07368574153068323"/><inertia ixx="3.684287076534163e-06" iyy="0.0005928942815711638" izz="0.0005928942815711638" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry><material name="steel"/></visual><collision><origin xyz="-0.155125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.006" length="0.31025"/></geometry></collision></link>
  <joint name="z_pa3" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="z_proximal"/><child link="z_bar2"/><axis xyz="0 1.0 0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="z_platform_side"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.01017876019763093"/><inertia ixx="3.766141273123444e-07" iyy="3.766141273123444e-07" izz="5.089380098815465e-07" ixy="0" ixz="0" iyz="0"/></inertial><visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry><material name="grey"/></visual><collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.012"/></geometry></collision></link>
  <joint name="z_platform_revolute" type="revolute"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="z_distal"/><child link="z_platform_side"/><axis xyz="0 0 1.0"/><limit lower="-1.5" upper="1.5" effort="0" velocity="10.0"/></joint>
  <link name="z_B"></link>
  <joint name="z_B_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="z_proximal"/><child link="z_B"/></joint>
  <link name="z_C"></link>
  <joint name="z_C_fixed" type="fixed"><origin xyz="0 0 -0.04" rpy="0 0 0"/><parent link="z_distal"/><child link="z_C"/></joint>
  <link name="z_bar1_mid"></link>
  <joint name="z_bar1_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="z_bar1"/><child link="z_bar1_mid"/></joint>
  <link name="z_bar2_mid"></link>
  <joint name="z_bar2_mid_fixed" type="fixed"><origin xyz="-0.155125 0 0" rpy="0 0 0"/><parent link="z_bar2"/><child link="z_bar2_mid"/></joint>
  <link name="z_bar2_end"></link>
  <joint name="z_bar2_end_fixed" type="fixed"><origin xyz="-0.31025 0 0" rpy="0 0 0"/><parent link="z_bar2"/><child link="z_bar2_end"/></joint>
  <link name="z_pa4"></link>
  <joint name="z_pa4_fixed" type="fixed"><origin xyz="0 0 -0.08" rpy="0 0 0"/><parent link="z_distal"/><child link="z_pa4"/></joint>
  <link name="z_mount"></link>
  <joint name="z_mount_fixed" type="fixed"><origin xyz="0 0 0" rpy="0 0 0"/><parent link="z_platform_side"/><child link="z_mount"/></joint>
</robot>
