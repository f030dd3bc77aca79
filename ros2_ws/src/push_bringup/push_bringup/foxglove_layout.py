"""The Foxglove layout of the live view (layouts/push_graph.json), built with foxglove-sdk's
typed layout model so that it is a layout Foxglove reads:

- the camera image as the bridge annotates it (/live_view/annotated_image: the mask,
  contour, VCOM, PCOM, the chosen push and the candidates drawn into it), calibrated by
  /camera/camera_info, with the planner's markers (/planner/markers) enabled too;
- a 3D view of the table frame with the markers (candidates, chosen push, VCOM, PCOM),
  placed by the bridge's /tf (table -> camera);
- /pcom (the PPE estimate) over time, x and y, beside the ground truth /sim/pcom.

    python -m push_bringup.foxglove_layout ros2_ws/src/push_bringup/layouts/push_graph.json

(the file is installed to share/push_bringup/layouts/). In Foxglove: Layouts, Import
from file, then connect to the bridge (`ros2 run push_bringup foxglove_bridge`) or
open a recorded bag.
"""
import json
import sys
from pathlib import Path

LAYOUT_NAME = 'push_graph.json'
IMAGE, CAMERA_INFO, MARKERS = '/live_view/annotated_image', '/camera/camera_info', '/planner/markers'
PLOTTED = [('/pcom.point.x', 'PCOM x (PPE)'), ('/pcom.point.y', 'PCOM y (PPE)'),
           ('/sim/pcom.point.x', 'PCOM x (ground truth)'), ('/sim/pcom.point.y', 'PCOM y (ground truth)')]


def layout():
    """The layout, as a foxglove.layouts.Layout."""
    import foxglove.layouts as fl
    markers = {MARKERS: fl.BaseRendererRosMarkerTopicSettings(visible=True)}
    image = fl.ImagePanel(title='camera: mask, VCOM, PCOM, chosen push, candidates', config=fl.ImageConfig(
        topics=markers,
        image_mode=fl.ImageModeConfig(image_topic=IMAGE, calibration_topic=CAMERA_INFO)))
    scene = fl.ThreeDeePanel(title='table', config=fl.ThreeDeeConfig(follow_tf='table', topics=markers))
    plot = fl.PlotPanel(title='PCOM over time', config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=value, label=label) for value, label in PLOTTED], show_legend=True))
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=2, content=image),
        fl.SplitItem(proportion=1, content=fl.SplitContainer(direction='column', items=[
            fl.SplitItem(proportion=1, content=scene), fl.SplitItem(proportion=1, content=plot)]))]))


def layout_text():
    """The layout file's text: the SDK's JSON, indented."""
    return json.dumps(json.loads(layout().to_json()), indent=2) + '\n'


def installed_layout():
    """The installed layout file (share/push_bringup/layouts/push_graph.json)."""
    from push_bringup.executables import package_prefix
    return package_prefix('push_bringup') / 'share' / 'push_bringup' / 'layouts' / LAYOUT_NAME


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print('usage: python -m push_bringup.foxglove_layout OUT.json', file=sys.stderr)
        return 2
    Path(argv[0]).write_text(layout_text())
    return 0


if __name__ == '__main__':
    sys.exit(main())
