# State of the wrist controller at one control step, published at every step (its rate), from the start.
# header.stamp is the control instant; a tendon command with the same stamp was published just before
# this message exactly when `tensions` is not empty.
std_msgs/Header header
# "computed_torque", "pid", "hold" or "disabled".
string mode
# Stamp of the newest joint state (its camera image) received by this step, used or refused by the state
# estimator's gate (StateEstimate.camera_rejected counts those); zero when there was none.
builtin_interfaces/Time feedback_stamp
# Stamp of the motor state (/wrist/motor_state) the state estimator had fused by this step; zero when it
# fused none (the estimator off, or no motor state yet).
builtin_interfaces/Time motor_state_stamp
# wrist_flexion, wrist_deviation.
string[] joint_names
float64[] desired_positions       # rad
float64[] desired_velocities      # rad/s
float64[] desired_accelerations   # rad/s^2
float64[] measured_positions      # rad
float64[] measured_velocities     # rad/s
float64[] position_errors         # rad, desired - measured
float64[] velocity_errors         # rad/s, desired - measured
# Generalised force tau of the model's coordinates (eq. 20), in the model's units.
float64[] generalized_forces
# Tendon names and the tensions commanded (N).
string[] tendon_names
float64[] tensions
