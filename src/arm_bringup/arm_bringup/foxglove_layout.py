"""The Foxglove layouts of our runs, written with foxglove-sdk's layout API. They serve a live run (`--set
foxglove=true`), `arm play` and an MCAP opened in Foxglove alike.

- flex2: the arm in 3D (/arm/markers, with the reference's ghost), the tracking errors e1 … e8
  (/arm/tracking_error, e = x − x̃ at the display rate) and the motor currents (/arm/applied_current).
- urdf: an arm from its URDF in 3D twice: the sim's /arm/markers (the file's own solids and meshes, the motors,
  the reference's ghost), and beside it Foxglove's own drawing of the /robot_description URDF, its joints moved
  by /joint_states (the rotors' entries, names the file does not have, are left aside by Foxglove).

    python -m arm_bringup.foxglove_layout docs/foxglove/flex2.json     # (re)write a file: the layout its name says
    python -m arm_bringup.foxglove_layout docs/foxglove/urdf.json
"""
from __future__ import annotations

import sys
from pathlib import Path

from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES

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


def _markers_panel(title: str):
    """The sim's /arm/markers, in their frame "world"."""
    import foxglove.layouts as fl
    return fl.ThreeDeePanel(title=title, config=fl.ThreeDeeConfig(
        fixed_frame="world", follow_tf="world",
        topics={"/arm/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True)}))


def flex2_layout():
    import foxglove.layouts as fl
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("position errors e1 e3 e5 e7 [rad]", POSITION_ERRORS)),
        fl.SplitItem(content=_plot("velocity errors e2 e4 e6 e8 [rad/s]", VELOCITY_ERRORS)),
        fl.SplitItem(content=_plot("motor currents [A]", CURRENTS)),
    ])
    arm = _markers_panel("flex2 (grey: the arm; green: the reference)")
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=1, content=arm), fl.SplitItem(proportion=1, content=plots)]))


def urdf_layout():
    """The URDF panel names no frame: Foxglove shows the file's root link, whatever the arm calls it."""
    import foxglove.layouts as fl
    markers = _markers_panel("the sim's markers (the URDF's shapes; green: the reference)")
    urdf = fl.ThreeDeePanel(title="/robot_description, moved by /joint_states", config=fl.ThreeDeeConfig(
        topics={"/robot_description": fl.BaseRendererUrdfTopicSettings(
            visible=True, control_mode="jointStates", joint_states_topic="/joint_states", display_mode="visual")}))
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=1, content=markers), fl.SplitItem(proportion=1, content=urdf)]))


LAYOUTS = {"flex2": flex2_layout, "urdf": urdf_layout}


def layout_json(name: str = "flex2") -> str:
    return LAYOUTS[name]().to_json() + "\n"


def main(argv) -> int:
    out = Path(argv[0])
    if out.stem not in LAYOUTS:
        print(f"foxglove_layout: the file's name {out.name!r} names no layout: allowed "
              f"{', '.join(f'{n}.json' for n in LAYOUTS)}", file=sys.stderr)
        return 2
    out.write_text(layout_json(out.stem))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
