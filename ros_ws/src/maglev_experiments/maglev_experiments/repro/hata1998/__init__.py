"""Hata (1998): the structured-uncertainty mu design of a levitated ball.

``problem``: the thesis's nominal model, weights and generalized plants, registered as the mu
problems ``hata1998-additive``, ``hata1998-structured`` and ``hata1998-structured-1.2mm``
(entry-point group ``maglev.mu_problems``); ``flights``: the 10 kHz flights of the designs through
the graph (Table 8.2); ``report`` (``maglev repro hata1998``): designs, mu plots, flights, report.
"""
