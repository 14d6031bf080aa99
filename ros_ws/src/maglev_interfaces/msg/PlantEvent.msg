# Something the plant did that a user must know about. The state afterwards is defined:
# CONTACT holds the body at the magnet, DROP leaves it fallen at the sensor range end.
uint8 CONTACT=1
uint8 DROP=2
uint8 SATURATION=3
uint8 RECOVERED=4
uint8 REJECTED_INPUT=5
std_msgs/Header header
uint64 sample_index
uint8 kind
# Channel (sensor or coil) concerned; -1 for the whole plant.
int32 channel
string detail
