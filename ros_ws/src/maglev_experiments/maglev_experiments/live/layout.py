"""The Foxglove layout of a maglev rig, built with the SDK's own layout types (``foxglove.layouts``).

Left, four time plots on plant time: every sensor's gap (m), coil current (A), the controller's
command (A or V) and the voice-coil forcing (N). Right, the phase plane of the plant state
(``plant_state.state[0]`` against ``state[1]``: position and velocity of the first body; the plant
publishes ``plant_state`` with ``--state-decimation N``), the plant events (contact, drop,
saturation, ...) and the controller status. The file shipped beside the package
(``foxglove/maglev_rig.layout.json``) is this module's output; a test keeps them equal.
Regenerate it with
``python -m maglev_experiments.live.layout > ros_ws/src/maglev_experiments/foxglove/maglev_rig.layout.json``.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import foxglove.layouts as fl

#: The first channels of each array topic that the plots show (a plate has five sensors and coils).
CHANNELS = 5


def _series(topic_field: str, label: str, n: int = CHANNELS) -> list[Any]:
    return [fl.PlotSeries(value=f"{topic_field}[{k}]", label=f"{label} {k}" if n > 1 else label,
                          timestamp_method="headerStamp") for k in range(n)]


def _plot(title: str, series: list[Any], y_label: str) -> Any:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=series, y_axis_label=y_label, x_axis_val="timestamp", is_synced=True, show_legend=True,
        legend_display="floating", time_window_mode="sliding", following_view_width=2.0))


def rig_layout() -> Any:
    """The layout: four synced time plots beside a phase plane, the events and the controller status."""
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=_plot("gap", _series("/gap.gap_m", "gap"), "gap (m)")),
        fl.SplitItem(content=_plot("coil current", _series("/coil_current.current_a", "coil"), "current (A)")),
        fl.SplitItem(content=_plot("command", _series("/coil_command.value", "command"), "command (A or V)")),
        fl.SplitItem(content=_plot("forcing", [fl.PlotSeries(value="/force.force_n", label="voice coil",
                                                             timestamp_method="headerStamp")], "force (N)")),
    ])
    phase = fl.PlotPanel(title="phase plane", config=fl.PlotConfig(
        paths=[fl.PlotSeries(value="/plant_state.state[1]", x_value_path="/plant_state.state[0]",
                             label="state[1] against state[0]")],
        x_axis_val="custom", x_axis_label="state[0] (position, m)", y_axis_label="state[1] (velocity, m/s)",
        time_range="all"))
    side = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=2, content=phase),
        fl.SplitItem(content=fl.RawMessagesPanel(title="plant events",
                                                 config=fl.RawMessagesConfig(topic_path="/plant_events"))),
        fl.SplitItem(content=fl.RawMessagesPanel(title="controller status",
                                                 config=fl.RawMessagesConfig(topic_path="/controller_status"))),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=plots), fl.SplitItem(proportion=2, content=side)]))


def layout_json() -> str:
    """:func:`rig_layout` as the JSON the Foxglove app imports (indented, one trailing newline)."""
    return json.dumps(json.loads(rig_layout().to_json()), indent=2) + "\n"


if __name__ == "__main__":
    sys.stdout.write(layout_json())
