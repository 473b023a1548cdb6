<!-- flex2-point with `ros2 launch arm_bringup flex2.launch.xml` (a full ROS 2 Jazzy install).
     The same nodes as flex2.launch.py and compose.yaml, with the committed parameter files that
     `python -m arm_bringup.params_export flex2-point src/arm_bringup/params/flex2-point` generates.
     The recorder writes bags/flex2-point (relative to the working directory; it must not exist yet). -->
<launch>
  <node pkg="arm_recording" exec="recorder" name="recorder" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/recorder.yaml"/>
  </node>
  <node pkg="arm_control" exec="reference" name="reference" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/reference.yaml"/>
  </node>
  <node pkg="arm_control" exec="lqr_pid" name="lqr_pid" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/lqr_pid.yaml"/>
  </node>
  <node pkg="arm_control" exec="feedforward" name="feedforward" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/feedforward.yaml"/>
  </node>
  <node pkg="arm_motor_drive" exec="current_driver" name="current_driver" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/current_driver.yaml"/>
  </node>
  <node pkg="arm_sim" exec="sim" name="sim" output="screen">
    <param from="$(find-pkg-share arm_bringup)/params/flex2-point/sim.yaml"/>
  </node>
</launch>
