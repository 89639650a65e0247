<?xml version="1.0"?>
<!-- Marks this folder as the ROS package "ur_description", so that the URDF's package://ur_description/...
     meshes resolve inside it (irb140.urdf reads meshes only from inside a URDF's own package). -->
<package format="2">
  <name>ur_description</name>
  <version>1.2.7</version>
  <description>The UR5's URDF and meshes, as example-robot-data 6.0.0 ships them (README.md)</description>
  <maintainer email="noreply@example.invalid">irb140</maintainer>
  <license>BSD</license>
</package>
