"""The analysis of a recording without ROS.

    from arm_analysis import load, analyze
    rec = load(path)                         # arrays paired by stamp (the module: arm_analysis.recording)
    report, module = analyze(path)           # the recording's system's report (arm_analysis.system_report)
"""
from arm_analysis.recording import Recording, Series, load
from arm_analysis.system_report import analyze

__all__ = ["load", "analyze", "Recording", "Series"]
