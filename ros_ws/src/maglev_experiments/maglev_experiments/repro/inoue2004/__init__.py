"""Inoue et al. (2004): the forced ball's nonlinear resonance and period doubling.

``report`` (``maglev repro inoue2004``): Figs. 3-9 by continuation of the PD loop, with the
paper's forcing amplitudes and the theory's numbers next to ours.
"""
