# Actuator command for the sample period that starts at header.stamp, one entry per channel.
uint8 MODE_CURRENT=0
uint8 MODE_VOLTAGE=1
std_msgs/Header header
# The gap sample this command answers (lock-step pairs command k with gap k).
uint64 sample_index
# MODE_CURRENT: value is a coil current command in A; MODE_VOLTAGE: a coil voltage in V.
uint8 mode
float64[] value
