# A plant's claim on its rig (its namespace on a DDS domain): published when the plant starts and
# every claim period after that, transient-local so a node that starts later hears it at once.
# A claim not heard for the lease is stale (its plant stopped or died). Two live claims with
# different rig_id mean two plants answer on the same topics: the one that started later refuses.
std_msgs/Header header
# Random id of this plant process's claim (hex), unique per start.
string rig_id
# Wall-clock time (ns since the epoch) at which this plant started; the earlier start keeps the rig.
int64 started_ns
# Who holds it: node name (fully qualified), process id, model, mode, rate.
string node
int32 pid
string model
string mode
float64 rate_hz
# A node that misses claims for this long takes the plant as gone, s.
float64 lease_s
