# flex2 with `ros2 launch arm_bringup flex2.launch.yaml [scenario:=...] [set:="k=v ..."] [bag:=...]`
# (a full ROS 2 Jazzy install): the YAML twin of flex2.launch.xml, with the same arguments as
# flex2.launch.py, which it includes; the launch ends (returning 0) when the sim ends the run.
launch:
  - arg:
      name: scenario
      default: flex2-point
      description: scenario name (see `arm list`) or scenario file
  - arg:
      name: set
      default: ""
      description: setting overrides, space-separated key=value pairs
  - arg:
      name: bag
      default: ""
      description: bag directory the recorder creates (default bags/<scenario>)
  - include:
      file: $(find-pkg-share arm_bringup)/launch/flex2.launch.py
      arg:
        - name: scenario
          value: $(var scenario)
        - name: set
          value: $(var set)
        - name: bag
          value: $(var bag)
