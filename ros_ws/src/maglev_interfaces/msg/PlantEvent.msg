# Something the plant did that a user must know about. The state afterwards is defined:
# CONTACT holds the body at the magnet, DROP leaves it fallen at the sensor range end.
uint8 CONTACT=1
uint8 DROP=2
uint8 SATURATION=3
uint8 RECOVERED=4
uint8 REJECTED_INPUT=5
# Lock-step: no command (or force) for the pending sample within peer_timeout_s; PEER_RETURNED
# when one arrives again. A plant with a duration_s then stops and exits non-zero.
uint8 PEER_TIMEOUT=6
uint8 PEER_RETURNED=7
# Another plant claims this rig (same namespace and domain): detail names it. The plant that
# started later stops at once and exits non-zero; the earlier one reports it and goes on.
uint8 SECOND_PLANT=8
# Realtime: the plant cannot hold its rate (samples computed later than one period, see /diagnostics).
uint8 BEHIND_SCHEDULE=9
# A fixture (Hata's shim, the plant's fixture_gap_m) is engaged: the body came against the shim
# (FIXTURE_HELD) or left it (FIXTURE_RELEASED: the drop-off, the magnetic force fell below the
# weight). Neither is a fault; landing on the fixture's floor is silent.
uint8 FIXTURE_HELD=10
uint8 FIXTURE_RELEASED=11
std_msgs/Header header
uint64 sample_index
uint8 kind
# Channel (sensor or coil) concerned; -1 for the whole plant.
int32 channel
string detail
