"""The analysis of a recording without ROS: `from arm_analysis import load; rec = load(path)` (arm_analysis.load)."""
from arm_analysis.load import Recording, Series, load

__all__ = ["load", "Recording", "Series"]
