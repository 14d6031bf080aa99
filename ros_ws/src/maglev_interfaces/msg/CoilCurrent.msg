# Coil currents at one sample, one entry per coil channel.
std_msgs/Header header
uint64 sample_index
float64[] current_a
