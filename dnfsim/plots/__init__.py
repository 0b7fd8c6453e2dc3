"""Matplotlib figures (PNG) of results: the paper's Figs. 3-6 and the run diagnostics.

Every function takes result objects (never a simulator), so figures drawn live and figures
redrawn from a log are the same.
"""

from dnfsim.plots.common import Style
from dnfsim.plots.flight import flight_figures
from dnfsim.plots.kinematic import kinematic_figures

__all__ = ["Style", "flight_figures", "kinematic_figures"]
