"""The Foxglove layout of flex2's runs, written with foxglove-sdk's layout API: the arm in 3D (/arm/markers,
with the reference's ghost), the tracking errors e1 … e8 (/arm/tracking_error, e = x − x̃ at the display rate)
and the motor currents (/arm/applied_current). It serves a live run (`--set foxglove=true`), `arm play` and an
MCAP opened in Foxglove alike.

    python -m arm_bringup.foxglove_layout docs/foxglove/flex2.json     # (re)write the file in the repository
"""
from __future__ import annotations

import sys
from pathlib import Path

from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES

# e1 … e8 are flex2's states in order: per joint (link1, link2, motor1, motor2) its position, then its velocity.
POSITION_ERRORS = [(f"e{2 * i + 1} {joint}", f"/arm/tracking_error.position[{i}]")
                   for i, joint in enumerate(JOINT_NAMES)]
VELOCITY_ERRORS = [(f"e{2 * i + 2} {joint} rate", f"/arm/tracking_error.velocity[{i}]")
                   for i, joint in enumerate(JOINT_NAMES)]
CURRENTS = [(f"{motor} [A]", f"/arm/applied_current.effort[{i}]") for i, motor in enumerate(MOTOR_NAMES)]


def _plot(title: str, series):
    import foxglove.layouts as fl
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=path, label=label, enabled=True, timestamp_method="receiveTime")
               for label, path in series],
        show_legend=True, legend_display="floating", is_synced=True, x_axis_val="timestamp"))


def flex2_layout():
    import foxglove.layouts as fl
    arm = fl.ThreeDeePanel(title="flex2 (grey: the arm; green: the reference)", config=fl.ThreeDeeConfig(
        fixed_frame="world", follow_tf="world",
        topics={"/arm/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True)}))
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("position errors e1 e3 e5 e7 [rad]", POSITION_ERRORS)),
        fl.SplitItem(content=_plot("velocity errors e2 e4 e6 e8 [rad/s]", VELOCITY_ERRORS)),
        fl.SplitItem(content=_plot("motor currents [A]", CURRENTS)),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=1, content=arm), fl.SplitItem(proportion=1, content=plots)]))


def layout_json() -> str:
    return flex2_layout().to_json() + "\n"


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(layout_json())
