# External excitation applied over the sample period that starts at header.stamp.
std_msgs/Header header
uint64 sample_index
# Voice-coil force on the levitated body in N; positive opens the gap (downward, as f0 cos(wt) in Inoue eq. 5).
float64 force_n
# Disturbance added to each actuator input, in the command's unit (A or V); empty means none.
float64[] actuator_offset
