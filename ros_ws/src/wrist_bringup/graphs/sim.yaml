description: >
  The whole wrist on the simulated rig: wrist_sim stands in for the camera and the Arduino (its emulated
  firmware listens on a pseudo-terminal that the real driver opens), the tracker measures the rendered
  images, the controller closes the loop through the driver, and the model service answers queries.
  Every node in the loop runs on the sim's /clock, which advances in lockstep with them (wrist_sim README).
  Under a namespace (namespace:=/left) the whole wrist moves: its topics, its services, its own /clock and
  its emulated port, so two sim graphs run side by side on one host.
arguments:
  port:
    default: /tmp/wrist_sim$(var namespace)/ttyWRIST
    description: >-
      the emulated Arduino's serial port (a link to a pseudo-terminal) that the driver opens; one graph
      holds it at a time
  mode:
    default: null
    description: the controller's law, computed_torque or pid (default wrist_control.yaml's)
  use_sim_time:
    default: true
    description: >-
      the loop's nodes on the sim's /clock (true; the lockstep needs it) or on the wall clock (only with
      wrist_sim's lockstep false)
# Each sim graph keeps its own time: under a namespace /clock moves with it (a no-op in the root).
remappings: {/clock: clock}
nodes:
  - name: wrist_sim
    package: wrist_sim
    executable: sim_node
    params_files: [wrist_sim/config/wrist_sim.yaml]
    parameters:
      link_path: $(var port)
  - name: wrist_driver
    package: wrist_driver
    executable: driver_node
    params_files: [wrist_driver/config/wrist_driver.yaml]
    parameters:
      use_sim_time: $(var use_sim_time)
      autostart: true
      port: $(var port)
      # Its mapping (spool, zero lengths, compliance, speed) it derives from the same wrist.yaml as the sim:
      # the nominal description, whatever the sim's mismatch (tests/test_description_agreement.py).
      # The emulated Arduino answers from a thread of the sim process, which shares two cores with the whole
      # graph: give its replies more slack than the real board's before the link counts as lost (wall time:
      # the serial link is real even on the simulated rig; its watchdog and staleness run on sim time).
      reply_timeout: 0.1
      max_retries: 5
      # One STATUS poll at every /clock step (wrist_sim's clock_period, 0.01 s), asked for on the node's sim
      # clock and published stamped with it: the lockstep waits for each motor state, so every one holds the
      # emulated device's state at its stamp, and the controller has it before its next tick (wrist_sim
      # README). The pty has no baud rate to budget (the real board's 115200 Bd does: wrist_driver.yaml).
      status_clock: node
      status_period: 0.01
  - name: aruco_tracker
    package: aruco_tracker
    executable: tracker_node
    params_files: [aruco_tracker/config/aruco_tracker.yaml]
    parameters: {use_sim_time: $(var use_sim_time)}
    # The rig relays the tracker's joint states to wrist/joint_states at their release time (the camera's
    # and the tracker's latency, wrist_sim.yaml); the tracker's own output stays on this topic.
    remappings: {wrist/joint_states: sim/tracker/joint_states}
  - name: wrist_controller
    package: wrist_control
    executable: controller_node
    params_files: [wrist_control/config/wrist_control.yaml]
    parameters: {use_sim_time: $(var use_sim_time), mode: $(var mode)}
  - name: wrist_model
    package: wrist_model
    executable: model_node
    params_files: [wrist_model/config/wrist_model.yaml]
    # Not in the loop: it answers requests and shows the last configuration. On the wall clock it does not
    # wake at every /clock message, which costs its multi-threaded executor a quarter of a core (measured:
    # the whole graph ran 1.15x real time with it on sim time, 1.48x without).
    parameters: {use_sim_time: false}
