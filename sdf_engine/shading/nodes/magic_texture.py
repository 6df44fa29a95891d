"""Magic Texture: sines and cosines of the point's sums, fed back into each other Depth times
and scaled by Distortion, as Blender's (its pattern is this exact sequence of steps)."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, shader_node

DEPTHS = tuple(range(11))  # Blender's int property turbulence_depth, 0 to 10
# Step k (taken where Depth > k): the axis it sets, its function and sign, and the signs of x,
# y and z in the function's argument.
STEPS = (
    ("y", "-cos", (1, -1, 1)), ("x", "cos", (1, -1, -1)), ("z", "sin", (-1, -1, -1)),
    ("x", "-cos", (-1, 1, -1)), ("y", "-sin", (-1, 1, 1)), ("y", "-cos", (-1, 1, 1)),
    ("x", "cos", (1, 1, 1)), ("z", "sin", (1, 1, -1)), ("x", "-cos", (-1, -1, 1)),
    ("y", "-sin", (1, -1, 1)),
)  # fmt: skip


def _sum(signs) -> str:
    return "".join(f"{'-' if s < 0 else '+'} {a} " for s, a in zip(signs, "xyz", strict=True))


def _glsl(depth: int) -> str:
    steps = [
        f"    {axis} = {fn}({_sum(signs).lstrip('+ ').strip()}) * d;"
        for axis, fn, signs in STEPS[:depth]
    ]
    lines = "\n".join(["    x *= d;", "    y *= d;", "    z *= d;", *steps] if depth else [])
    return f"""
void sn_magic_texture_{depth}(vec3 v, float scale, float d, out vec3 color, out float fac) {{
    // within one period: sin and cos of large coordinates lose their precision
    vec3 p = mod(v * scale, 2.0 * SDF_PI);
    float x = sin((p.x + p.y + p.z) * 5.0);
    float y = cos((-p.x + p.y - p.z) * 5.0);
    float z = -cos((-p.x - p.y + p.z) * 5.0);
{lines}
    if (d != 0.0) {{
        x /= 2.0 * d;
        y /= 2.0 * d;
        z /= 2.0 * d;
    }}
    color = vec3(0.5 - x, 0.5 - y, 0.5 - z);
    fac = (color.x + color.y + color.z) / 3.0;
}}"""


@shader_node(
    id="magic_texture",
    blender="ShaderNodeTexMagic",
    label="Magic Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("Scale", FLOAT, 5.0),
        In("Distortion", FLOAT, 1.0),
    ],
    outputs=[Out("Color", COLOR), Out("Fac", FLOAT)],
    menus=[Menu("turbulence_depth", DEPTHS)],
    glsl=_glsl,
    per_menus=True,
)
def magic_texture(depth, v, scale, distortion):
    p = np.mod(v * scale[:, None], 2.0 * np.pi)
    w = {
        "x": np.sin(p.sum(-1) * 5.0),
        "y": np.cos((-p[:, 0] + p[:, 1] - p[:, 2]) * 5.0),
        "z": -np.cos((-p[:, 0] - p[:, 1] + p[:, 2]) * 5.0),
    }
    d = distortion
    if depth:
        w = {a: value * d for a, value in w.items()}
    functions = {"sin": np.sin, "cos": np.cos}
    for axis, fn, signs in STEPS[:depth]:
        argument = sum(s * w[a] for s, a in zip(signs, "xyz", strict=True))
        value = functions[fn.lstrip("-")](argument)
        w[axis] = (-value if fn.startswith("-") else value) * d
    scale_back = np.where(d != 0.0, 2.0 * d, 1.0)
    color = np.stack([0.5 - w[a] / scale_back for a in "xyz"], axis=-1)
    return color, color.mean(-1)
