# Gap sensor readings at one sample: one entry per sensor (1 for a ball, 5 for the plate).
# header.stamp is the sample's (simulation) time; sample_index counts samples from 0.
std_msgs/Header header
uint64 sample_index
# Measured gap in metres, after the sensor's range and quantisation (what a controller sees).
float64[] gap_m
# False where the target is outside the sensor's range (the reading is then clamped to the range end).
bool[] in_range
