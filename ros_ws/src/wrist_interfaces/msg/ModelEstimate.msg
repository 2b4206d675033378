# The controller's online estimate of what its model does not know (wrist_control adaptation.py).
std_msgs/Header header
# The rig's spring rate over the model's nominal one (1 = as modelled).
float64 spring_rate_scale
# The payload the hand carries (kg).
float64 payload_mass
# Row-major 2x2 covariance of (spring_rate_scale, payload_mass).
float64[4] covariance
# Quasi-static control ticks the estimate has used; 0 = still the prior (1, 0 kg).
uint32 samples
# False: adaptation is off (parameter adaptation, or the kinematic PID law); the fields are the prior.
bool active
