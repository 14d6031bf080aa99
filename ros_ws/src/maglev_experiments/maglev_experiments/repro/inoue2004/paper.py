"""What Inoue et al. (2004) give: the parameter set, forcing amplitudes and the published marks.

One home for the paper's numbers; the demo goals (:mod:`.demo_goals`) and the report
(:mod:`.report`) take them from here.
"""

PARAMS = "inoue2004_theory"  # eq. (10)
F0_MAIN_N, F0_SUPER_N = 0.98, 3.92  # Figs. 3-6 and 7-8
F0S_N = (0.98, 1.96, 2.94, 3.92)  # Fig. 9(b), alpha = 0.008
ALPHAS = (0.005, 0.008, 0.010, 0.011, 0.012)  # Fig. 9(a)
PAPER_ALPHA_LIMIT = 0.013  # section 4
PAPER_PD_HZ = (12.2, 12.3)  # Fig. 6: period 1 at 12.3 Hz, period 2 at 12.2 Hz
