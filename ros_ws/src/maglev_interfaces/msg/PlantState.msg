# Truth state of the simulated plant (not a measurement), SI units named in state_names.
std_msgs/Header header
uint64 sample_index
string model
string[] state_names
float64[] state
