"""Built-in control laws; importing this package registers them.

A new law is a new module here with one :class:`~maglev_control.registry.ControlLaw` subclass
decorated with :func:`~maglev_control.registry.register_law`, imported below.
"""

from maglev_control.laws.file_law import FileLawSettings, HinfLaw, MuLaw
from maglev_control.laws.lqr import LQRLaw, LQRSettings
from maglev_control.laws.open_loop import OpenLoopLaw, OpenLoopSettings
from maglev_control.laws.pd import PDGains, PDLaw, PDSettings, design_pd_by_lqr

__all__ = [
    "FileLawSettings", "HinfLaw", "LQRLaw", "LQRSettings", "MuLaw", "OpenLoopLaw", "OpenLoopSettings",
    "PDGains", "PDLaw", "PDSettings", "design_pd_by_lqr",
]
