"""Orchestration of a running rig over ROS 2: bringing a graph up in this process
(:mod:`.graph`), a recorded experiment session (:mod:`.session`), what a running rig says of
itself (:mod:`.info`) and its parameters (:mod:`.param_client`; params files: :mod:`.param_file`,
:mod:`.param_load`).
"""
