"""Time: the current frame (with subframe) and the time in seconds, for animating any value."""

from ...registry import FLOAT, Kind, op


@op(
    id="time",
    kind=Kind.INPUT,
    label="Time",
    category="Input",
    icon='TIME',
    outputs=(("frame", FLOAT), ("seconds", FLOAT)),
)
def input_time(params, scene):
    return {"frame": scene.frame, "seconds": scene.frame / max(scene.fps, 1e-6)}
