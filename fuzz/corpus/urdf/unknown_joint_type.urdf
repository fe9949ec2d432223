<robot name="bad">
<link name="base"/> <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link> <joint name="slide" type="slider"><parent link="base"/><child link="arm"/></joint>
</robot>
