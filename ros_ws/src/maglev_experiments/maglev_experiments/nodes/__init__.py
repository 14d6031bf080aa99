"""The ROS 2 nodes of maglev_experiments, thin adapters over ROS-free cores: the experiment node
(action server, over :mod:`maglev_experiments.protocols`), its goal server, the forcing node and
the recorder (over :mod:`maglev_experiments.bags`).
"""
