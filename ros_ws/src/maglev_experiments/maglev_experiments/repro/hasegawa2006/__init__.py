"""Hasegawa et al. (2006): mu vs LQR on a thin steel plate whose thickness varies.

``problem``: the plate's mu problem (eqs. 10-14, registered as ``hasegawa2006``), its controller
file and D-K design; ``study``: the LQR matched to the mu design's noise response; ``cases``,
``plots``, ``bags``, ``report_text``; ``report`` (``maglev repro hasegawa2006``).
"""
