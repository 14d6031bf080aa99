"""Experiments, recording, analysis and the ``maglev`` command-line tool."""

__version__ = "0.1.0"
__all__ = ["__version__"]
