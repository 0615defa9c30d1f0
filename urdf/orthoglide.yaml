# Loop closures of orthoglide.urdf (Extended-URDF convention):
# closed_loop lists frame pairs to close, type gives 3d (points coincide)
# or 6d (frames welded), name_mot lists the actuated joints.
closed_loop:
- [x_bar2_end, x_pa4]
- [y_bar2_end, y_pa4]
- [z_bar2_end, z_pa4]
- [y_mount, platform_mount_y]
- [z_mount, platform_mount_z]
type: [3d, 3d, 3d, 6d, 6d]
name_mot: [x_actuator, y_actuator, z_actuator]
