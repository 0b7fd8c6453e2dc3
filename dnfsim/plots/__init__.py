"""Matplotlib figures (PNG, SVG or PDF) of results: the paper's Figs. 3-6 and the run
diagnostics (:mod:`dnfsim.plots.kinematic`, :mod:`dnfsim.plots.flight`), the ladder
(:mod:`dnfsim.plots.ladder`); :mod:`dnfsim.plots.data` prepares what they draw without
matplotlib.

Every function takes result objects (never a simulator), so figures drawn live and figures
redrawn from a log are the same.
"""
