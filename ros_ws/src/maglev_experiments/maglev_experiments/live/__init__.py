"""Live view: a Foxglove WebSocket server fed from the graph or a bag (``maglev view``).

The defaults live here, without importing ``foxglove`` (the command line reads them to build its
help): :mod:`.bridge` is the server, :mod:`.layout` the shipped layout, :mod:`.client` a minimal
client of the protocol.
"""

#: Foxglove's default WebSocket port; the app's "Open connection" dialog proposes ws://localhost:8765.
DEFAULT_PORT = 8765
#: Loopback by default: a rig's data is not served to the network unless asked (``--host 0.0.0.0``).
DEFAULT_HOST = "127.0.0.1"
