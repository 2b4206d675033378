# Parameters of the simulated rig (wrist_sim sim_node, node name wrist_sim). Units: SI, rad.
wrist_sim:
  ros__parameters:
    # Plant integration step and rig step (s); /clock advances by this much per step.
    step: 0.005
    # Simulated seconds per wall second. 1.0 = real time (when the machine keeps up); 0.0 = as fast as possible.
    real_time_factor: 1.0
    # Period of /diagnostics (s, wall time).
    diagnostics_period: 1.0
    # Camera frames per simulated second (/camera/image_raw and /camera/camera_info).
    camera_rate: 30.0
    # Stable path of the emulated Arduino's serial port (a symlink to the pseudo-terminal, like
    # /dev/serial/by-id/...). The driver's `port` must name the same path.
    link_path: /tmp/wrist_sim/ttyWRIST
    # wrist_model YAML of the plant; empty = wrist_model's default config/wrist.yaml.
    wrist_config: ""
    # aruco_tracker marker layout to render; empty = aruco_tracker's default config/marker_layout.yaml.
    layout: ""
    # Parameter mismatch of the plant against the controller's nominal model: factors on the spring rate and
    # on the hand's mass (1.0 = the plant is the nominal model).
    spring_rate_factor: 1.0
    hand_mass_factor: 1.0
    # A payload (kg) the hand holds at its centre of mass, which the controller's model does not know (the
    # paper's hand is rated for 0.5 kg).
    payload_mass: 0.0
    # Camera sensor noise (grey levels, standard deviation).
    noise_sigma: 2.0
    # Seed of the camera noise.
    seed: 0
    # Lockstep: /clock advances only when the tracker has handled each frame, the controller each tick and
    # the driver each command (wrist_sim/lockstep.py has the cycle). Off: the rig free-runs on its pacing.
    lockstep: true
    # Wall time a node in the loop may take to answer before the rig names it in an ERROR (log and
    # /diagnostics) and goes on without it; wall time between errors naming what is missing at start.
    lockstep_timeout: 10.0
    startup_timeout: 60.0
    # Wall time the clock stays at 0 once the rig has seen every node of the loop, while they finish
    # discovering each other (a command sent before the driver matched the controller would be lost).
    discovery_settle: 0.5
    # Wall time before a frame or a /clock message that may have been lost (sensor-data QoS) is sent again.
    resend_period: 0.5
    # Where the tracker's joint states arrive (the sim graph remaps the tracker's /wrist/joint_states here):
    # the rig publishes each on /wrist/joint_states at its frame's release time (exposure + camera_latency
    # + tracking_latency), so the tracker computes while the loop runs and the controller sees its result
    # exactly as late as configured.
    tracker_joint_states: sim/tracker/joint_states
    # Hold /clock at 0 after start until ~/pause is called with false (a client can set up first).
    start_paused: false
    # The loop's delays, in sim time, whole numbers of steps. Exposure -> image on the wire (readout, camera
    # driver, transport); image -> joint state (the tracker's compute on the rig: the tracker computes in
    # zero sim time, so this is applied before it, by releasing the image later); a command -> its targets
    # in force at the device (DDS, 115200 Bd serial, the firmware's 1 kHz planner).
    camera_latency: 0.035
    tracking_latency: 0.015
    command_latency: 0.005
    # The controller's period (1 / wrist_controller's rate): the ticks the lockstep waits for.
    control_period: 0.01
    # Sim time between /clock messages (whole steps; it must divide control_period). The plant steps every
    # `step`; the nodes only need the clock when they can act, and each /clock wakes every node.
    clock_period: 0.01
    # Watchdog of the emulated firmware (s of sim time, like the real board's 200 ms on its own clock): it
    # disables the motors when no valid frame arrived for this long. The lockstep never lets sim time run past
    # it without a frame from the host, so it trips only when the host is really gone.
    firmware_watchdog: 0.2
