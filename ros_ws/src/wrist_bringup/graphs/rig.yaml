description: >
  The real rig: the Arduino Mega on a serial port, a camera driver publishing /camera/image_raw and
  /camera/camera_info (started separately, e.g. usb_cam or v4l2_camera), and this project's nodes on the
  wall clock. Every node reads the rig from wrist_model's config/wrist.yaml (the driver derives its mapping
  from it); give the board's stable path under /dev/serial/by-id/ (port:=). The driver starts unconfigured
  (autostart false): activate it deliberately.
  Under a namespace (namespace:=/left, with the camera driver's topics under it too) two rigs share a network.
arguments:
  port:
    default: null
    description: the Arduino's serial port (default wrist_driver.yaml's, a /dev/serial/by-id/ path)
  mode:
    default: null
    description: the controller's law, computed_torque or pid (default wrist_control.yaml's)
  use_sim_time:
    default: false
    description: every node on /clock (true when a bag or a simulator publishes it) or on the wall clock
nodes:
  - name: wrist_driver
    package: wrist_driver
    executable: driver_node
    params_files: [wrist_driver/config/wrist_driver.yaml]
    # /wrist/motor_state as wrist_driver.yaml has it: a STATUS poll every 0.02 s of the node clock, each
    # published stamped with when it was asked; not faster on the board's 115200 Bd link, which the 100 Hz
    # commands and these polls keep 77 % busy (bench/driver.md).
    parameters: {port: $(var port), use_sim_time: $(var use_sim_time)}
  - name: aruco_tracker
    package: aruco_tracker
    executable: tracker_node
    params_files: [aruco_tracker/config/aruco_tracker.yaml]
    parameters: {use_sim_time: $(var use_sim_time)}
  - name: wrist_controller
    package: wrist_control
    executable: controller_node
    params_files: [wrist_control/config/wrist_control.yaml]
    parameters: {mode: $(var mode), use_sim_time: $(var use_sim_time)}
  - name: wrist_model
    package: wrist_model
    executable: model_node
    params_files: [wrist_model/config/wrist_model.yaml]
    parameters: {use_sim_time: $(var use_sim_time)}
