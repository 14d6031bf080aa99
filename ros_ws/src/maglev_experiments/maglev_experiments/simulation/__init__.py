"""ROS-free closed loops: the Python runner that makes the nodes' calls (:mod:`.runner`), the
compiled per-sample loop (:mod:`.compiled`), Monte-Carlo trials (:mod:`.trials`) and periodic
orbits by shooting and continuation (:mod:`.orbits`).
"""
