"""Value and RGB: a number or a colour typed on the node (its output's own value)."""

from ..types import COLOR, FLOAT, In, Out, shader_node


@shader_node(
    id="value",
    blender="ShaderNodeValue",
    label="Value",
    inputs=[In("Value", FLOAT, 0.5)],
    outputs=[Out("Value", FLOAT)],
    output_value=True,
    glsl="""
void sn_value(float x, out float value) {
    value = x;
}""",
)
def value(x):
    return x


@shader_node(
    id="rgb",
    blender="ShaderNodeRGB",
    label="RGB",
    inputs=[In("Color", COLOR, (0.5, 0.5, 0.5))],
    outputs=[Out("Color", COLOR)],
    output_value=True,
    glsl="""
void sn_rgb(vec3 x, out vec3 color) {
    color = x;
}""",
)
def rgb(x):
    return x
