# Tendon targets from the controller to the driver.
# header.stamp is when the command was computed; the driver refuses stale commands.
std_msgs/Header header
# Tendon names, tendon_1 .. tendon_5 (DESIGN.md section 2); one entry per commanded tendon.
string[] names
# Desired tendon tension (N, >= 0: tendons only pull).
float64[] tensions
# Target tendon length from the base disc to the tip disc (m).
float64[] lengths
# Rates of change of the two above at header.stamp (m/s, N/s): the velocity feedforward of a streamed
# trajectory (joint_trajectory_controller's position + velocity convention). The driver moves each motor's
# target along them between commands. Empty = zero (the targets hold until the next command).
float64[] length_rates
float64[] tension_rates
