"""Color Ramp: Fac through the ramp's stops, as Cycles looks it up.

Blender evaluates a colour band between the two stops around Fac: the left stop's colour
before the first stop and for Constant, a blend for Linear, the same blend eased by
3t^2 - 2t^3 for Ease. Cycles renders a Color Ramp from a table of that band at 257 evenly
spaced points, blending the two entries around Fac (Constant: the entry at or below it), so
this node evaluates the band at those two entries and blends them: the same values, without
a table in memory. The stops' positions and colours are values (dragging a stop compiles
nothing); their count is structure. B-Spline and Cardinal interpolation and the HSV and HSL
colour modes are named in a warning and read as Linear and RGB."""

import numpy as np

from ..types import COLOR, FLOAT, In, Menu, Out, shader_node

INTERPOLATIONS = ("EASE", "CARDINAL", "LINEAR", "B_SPLINE", "CONSTANT")
MODES = ("RGB", "HSV", "HSL")
TABLE = 257  # Cycles: RAMP_TABLE_SIZE (256) intervals, so 257 entries
EASE, CONSTANT = INTERPOLATIONS.index("EASE"), INTERPOLATIONS.index("CONSTANT")


def _glsl(count: int) -> str:
    params = "".join(f", float pos_{k}, vec3 col_{k}, float alpha_{k}" for k in range(count))
    args = "".join(f", pos_{k}, col_{k}, alpha_{k}" for k in range(count))
    band = [f"vec3 sn_band_{count}(int kind, float x{params}, out float alpha) {{"]
    band += ["    vec4 r = vec4(col_0, alpha_0);"]
    for k in range(1, count):  # each stop at or below x takes over: the last one's segment
        band += [
            f"    if (x >= pos_{k - 1}) {{",
            f"        vec4 left = vec4(col_{k - 1}, alpha_{k - 1});",
            f"        vec4 right = vec4(col_{k}, alpha_{k});",
            f"        float t = clamp((x - pos_{k - 1}) / max(pos_{k} - pos_{k - 1}, 1e-30),"
            " 0.0, 1.0);",
            f"        t = kind == {EASE} ? t * t * (3.0 - 2.0 * t) : t;",
            f"        r = x < pos_{k} ? (kind == {CONSTANT} ? left : mix(left, right, t)) : right;",
            "    }",
        ]
    band += ["    alpha = r.w;", "    return r.xyz;", "}"]
    return (
        "\n".join(band)
        + f"""

void sn_color_ramp_{count}(int count, int kind, int mode, float fac{params}, out vec3 color,
                        out float alpha) {{
    // Cycles' table: the band at {TABLE} points, the two around fac blended
    float f = clamp(fac, 0.0, 1.0) * {TABLE - 1}.0;
    float i = clamp(floor(f), 0.0, {TABLE - 1}.0);
    float t = f - i;
    color = sn_band_{count}(kind, i / {TABLE - 1}.0{args}, alpha);
    if (kind != {CONSTANT} && t > 0.0) {{
        float next_alpha;
        vec3 next = sn_band_{count}(kind, (i + 1.0) / {TABLE - 1}.0{args}, next_alpha);
        color = mix(color, next, t);
        alpha = mix(alpha, next_alpha, t);
    }}
}}"""
    )


@shader_node(
    id="color_ramp",
    blender="ShaderNodeValToRGB",
    label="Color Ramp",
    inputs=[In("Fac", FLOAT, 0.5)],
    outputs=[Out("Color", COLOR), Out("Alpha", FLOAT)],
    menus=[
        Menu("color_ramp.elements"),  # the stop count (types.NodeType.elements)
        Menu("color_ramp.interpolation", INTERPOLATIONS, ("EASE", "LINEAR", "CONSTANT")),
        Menu("color_ramp.color_mode", MODES, ("RGB",)),
    ],
    elements="color_ramp.elements",
    repeat=(
        In("position", FLOAT, 0.0),
        In("color", COLOR, (0.0, 0.0, 0.0)),
        In("alpha", FLOAT, 1.0),
    ),
    glsl=_glsl,
)
def color_ramp(count, kind, mode, fac, *stops):
    positions = np.stack(stops[0::3], axis=-1)  # (N, count)
    colours = np.concatenate(
        [np.stack(stops[1::3], axis=1), np.stack(stops[2::3], axis=1)[..., None]], axis=-1
    )  # (N, count, 4)
    f = np.clip(fac, 0.0, 1.0) * (TABLE - 1)
    i = np.clip(np.floor(f), 0.0, TABLE - 1)
    t = f - i
    out = band(kind, i / (TABLE - 1), positions, colours)
    if kind != CONSTANT:
        after = band(kind, np.minimum(i + 1.0, TABLE - 1) / (TABLE - 1), positions, colours)
        out = np.where((t > 0.0)[:, None], out + (after - out) * t[:, None], out)
    return out[:, :3], out[:, 3]


def band(kind, x, positions, colours):
    """Blender's colour band at x (per point): the stops around it blended, eased or not."""
    out = colours[:, 0].copy()
    for k in range(1, positions.shape[1]):
        lo, hi = positions[:, k - 1], positions[:, k]
        left, right = colours[:, k - 1], colours[:, k]
        t = np.clip((x - lo) / np.maximum(hi - lo, 1e-30), 0.0, 1.0)
        t = t * t * (3.0 - 2.0 * t) if kind == EASE else t
        inside = left if kind == CONSTANT else left + (right - left) * t[:, None]
        segment = np.where((x < hi)[:, None], inside, right)
        out = np.where((x >= lo)[:, None], segment, out)
    return out
