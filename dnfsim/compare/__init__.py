"""How two models' runs differ: path distances, the comparison section of ``summary.json``."""

from dnfsim.compare.paths import distance_to_path
from dnfsim.compare.summary import closed_loop_summary, compare, deviation

__all__ = ["closed_loop_summary", "compare", "deviation", "distance_to_path"]
