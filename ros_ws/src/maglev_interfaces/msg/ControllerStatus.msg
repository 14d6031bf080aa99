# Published by the controller node every sample.
std_msgs/Header header
uint64 sample_index
# Name of the active control law (pd, lqr, hinf, mu, ...).
string law
# True where the command was clipped to the actuator limits.
bool[] saturated
# Command as sent, in the command's unit (A or V per mode of CoilCommand).
float64[] command
# Setpoint minus measured gap, m.
float64[] gap_error_m
# Empty when all is well; otherwise the reason (e.g. a measurement was out of range).
string error
