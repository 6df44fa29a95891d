"""Value: one number to link into any numeric input (several nodes can share it)."""

from ...registry import FLOAT, Kind, Param, op


@op(
    id="value",
    kind=Kind.INPUT,
    label="Value",
    category="Input",
    icon='NODE',
    params=[Param("value", FLOAT, 0.5)],
    outputs=(("value", FLOAT),),
)
def input_value(params, scene):
    return {"value": params["value"]}
