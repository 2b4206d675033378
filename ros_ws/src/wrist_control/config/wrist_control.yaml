# Parameters of the wrist controller (wrist_control controller_node, node name wrist_controller).
# SI units and rad. Gains are per joint: [wrist_flexion, wrist_deviation].
wrist_controller:
  ros__parameters:
    # "computed_torque": the paper's model-based law (eqs. 20-22, with the integral term below);
    # "pid": the kinematic PID baseline of the paper's Fig. 9.
    mode: computed_torque
    # Control loop rate (Hz, on the node's clock: sim time under the simulated rig).
    rate: 100.0
    # Wrist model YAML (wrist_model's format); empty = wrist_model's default config/wrist.yaml.
    wrist_config: ""
    # Computed torque gains: K_P (1/s^2), K_I (1/s^3), K_D (1/s). K_I = 0 is the paper's pure PD law.
    # Chosen through the whole simulated graph (make demo's study, computed torque, nominal and mismatch,
    # BENCHMARKS.md): with the feedforward of eq. 20, the streamed velocity feedforward and the adaptation
    # doing the tracking, the feedback only corrects what is left, and every bit of it carries the camera's
    # noise: K_D = 0 (the tracker's rate is its noisiest output: rate RMSE 0.81 -> 0.35 deg/s), K_I 1000
    # (2000 gives 0.42 deg/s; 500 leaves the mismatched rig's holds unconverged, 0.3-0.6 deg).
    kp: [10.0, 10.0]
    ki: [1000.0, 1000.0]
    kd: [0.0, 0.0]
    # Computed torque: the feedback error a_d - a passes a notch at the wrist's tendon mode (notch.py):
    # the tracker's noise near it, and the ringing the camera sees 50 ms late, would otherwise go back to the
    # spools and ring it again. 6.0 Hz: the nominal rig's mode at rest (bench/bench_mode.py: 5.97 Hz,
    # damping 0.215); damping 1.0 makes the notch 12 Hz wide at -3 dB, over the 5.4-7.8 Hz the rate error
    # peaks at across the poses, and costs 19 deg of phase at 1 Hz. Graph subset (computed torque, nominal,
    # smooth motions) at 32 microsteps: rate RMSE 0.093 deg/s without it, 0.083 at damping 0.5, 0.080 at 1.0.
    # 0 = no notch.
    feedback_notch_frequency: 6.0
    feedback_notch_damping: 1.0
    # Kinematic PID gains (dimensionless, 1/s, s): corrections of the reference angles. Chosen as the fastest
    # that stays stable with the tracker's latency (K_P 0.3 or more rings; PSO runs that ignored the latency
    # picked gains that oscillate on the simulated rig).
    pid_kp: [0.1, 0.1]
    pid_ki: [5.0, 5.0]
    pid_kd: [0.0, 0.0]
    # Anti-windup: bounds of the error integrals (rad*s) of the computed-torque law and of the kinematic PID.
    # K_I x integral_limit (200 rad/s^2) must reach what the mismatched rig needs before the adaptation has
    # learnt it. The PID's integral must reach the angle correction that stretches the tendons to the holding
    # tension (about 0.3 rad at 50 deg), hence its larger bound.
    integral_limit: 0.2
    pid_integral_limit: 0.3
    # Tension bounds (N). The lower one is the pretension that keeps the tendons taut; the upper one is the
    # motor torque over the spool radius (0.35 N*m / 8 mm = 43.75 N), with a margin.
    min_tension: 2.0
    max_tension: 40.0
    # Reference governor (governor.py): the desired motion never asks for more than these per joint, so a step
    # or an infeasible trajectory becomes the fastest motion the rig can follow (a reference within them passes
    # unchanged; the paper's 50 deg in 2 s peaks at 0.82 rad/s and 1.3 rad/s^2).
    max_rate: 1.0
    max_acceleration: 5.0
    # Online adaptation (adaptation.py, computed torque only): the springs' rate and the payload estimated
    # from the force balance wherever the wrist holds still, fed to the law's model; forgetting time (s).
    adaptation: true
    adaptation_memory: 30.0
    # The law puts a new estimate in force through two first-order lags of half this (s) each: the first
    # estimates after a motion otherwise moved every tendon by 8 steps (nominal) to 4.6 mm (mismatched)
    # within one tick, and the jerk rang the wrist's tendon mode. 0 = at once.
    adaptation_smoothing: 0.3
    # Carry each joint state from its stamp (the camera image's, 50-83 ms old) to the control instant:
    # "desired" along the desired motion (the tracking error at the image carried unchanged), "measured"
    # along its own measured rate (the tracker's rate is noisy), "none".
    feedback_prediction: desired
    # State estimator (estimator.py): the camera's joint states (30 Hz, 50-83 ms late, ~0.03 deg of noise)
    # fused in a Kalman filter per joint with the angles the spools' positions give through the model
    # (the driver's /wrist/tendon_state, every control period): the motors carry the estimate between images,
    # the images correct the motors' picture (tendon stretch, drift). The camera's raw joint states stay on
    # /wrist/joint_states; the estimate is on /wrist/state_estimate with its covariance. Off: the camera's.
    estimator: true
    # Its noise model: one image's angle noise (rad), the spools' angles' noise (rad), the spectral densities
    # of the unmodelled acceleration (rad^2/s^3) and of the drift between the spools' picture and the wrist
    # (rad^2/s), and the gate (standard deviations) beyond which a camera angle is refused and counted.
    # The drift density was chosen through the graph and in process (make demo's program, computed torque):
    # 1e-6 gave the nominal rig 0.021 deg / 0.178 deg/s but on the mismatched one in process the bias could
    # not follow the model's error fast enough (1.5-1.7 deg on three motions of four, the adaptation starved
    # of holds); 1e-5 gives 0.020 deg / 0.201 deg/s nominal and 0.09-0.15 deg mismatched (camera alone
    # 0.031 deg / 0.220 deg/s; 0.11-0.16 deg).
    estimator_camera_std: 0.0005
    estimator_motor_std: 0.0002
    estimator_acceleration_density: 4.0
    estimator_bias_density: 0.00001
    estimator_gate: 5.0
    # The driver's /wrist/motor_state older than this (s) means the commands do not reach the motors (driver
    # inactive, disconnected or dead): the loop holds its integrals, reports it, and on return re-plans from the
    # measured pose instead of jumping to where the reference went meanwhile. Its status arrives every 20 ms.
    actuation_timeout: 0.25
    # Feedback older than this (s) puts the controller on hold: it repeats its last command, reports WARN.
    feedback_timeout: 0.25
