# The joint state the controller uses, as its state estimator gives it (wrist_control estimator.py): the
# camera's joint states (/wrist/joint_states, late and at the camera rate) fused with the motor positions
# (/wrist/motor_state, at the control rate) through the wrist model. Published at every control step.
# header.stamp is the instant the estimate is for (the control step).
std_msgs/Header header
# wrist_flexion, wrist_deviation.
string[] joint_names
float64[] positions               # rad
float64[] velocities              # rad/s
# Row-major covariance of (positions, velocities): 2n x 2n for n joints (rad^2, rad^2/s, rad^2/s^2).
float64[] covariance
# The angle the motors' positions give through the model, minus the estimate's: what the camera has
# learnt about tendon stretch and model error (rad), one per joint.
float64[] proprioception_bias
# Stamps of the newest camera joint state and motor state fused; zero when none yet.
builtin_interfaces/Time camera_stamp
builtin_interfaces/Time motor_state_stamp
# Camera joint states and motor states fused so far, and camera joint states refused by the innovation gate.
uint32 camera_updates
uint32 motor_updates
uint32 camera_rejected
# "fused" (camera and motors), "camera" (the estimator off: the camera's joint state passed through), or
# "none" (no joint state yet).
string source
