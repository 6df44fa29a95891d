"""Brick Texture: rows of bricks in the XY plane, every Frequency-th row offset and squashed,
each brick tinted between the two colours by Blender's integer noise of its row and number,
with mortar between them (smoothed at its edge), as Blender's."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, shader_node

FREQUENCIES = tuple(range(100))  # Blender's int properties, 1 to 99

GLSL = """
// Blender's fast integer noise of a brick -> [0, 1)
float sn_brick_noise(uint n) {
    n = (n + 1013u) & 0x7fffffffu;
    n = (n >> 13) ^ n;
    uint nn = (n * (n * n * 60493u + 19990303u) + 1376312589u) & 0x7fffffffu;
    return 0.5 * (float(nn) / 1073741824.0);
}

// (Bias is `shift` here: `bias` is a name Metal's prelude uses)
void sn_brick_texture(int offset_frequency, int squash_frequency, vec3 v, vec3 color1,
                      vec3 color2, vec3 mortar_color, float scale, float mortar_size,
                      float mortar_smooth, float shift, float brick_width, float row_height,
                      float offset_amount, float squash_amount, out vec3 color, out float fac) {
    vec3 p = v * scale;
    int row = int(floor(p.y / row_height));
    float offset = 0.0;
    // (whether a row is a multiple: |row| % f, as % of a negative int is undefined in GLSL)
    if (offset_frequency != 0 && squash_frequency != 0) {
        brick_width *= abs(row) % squash_frequency != 0 ? 1.0 : squash_amount;
        offset = abs(row) % offset_frequency != 0 ? 0.0 : brick_width * offset_amount;
    }
    int brick = int(floor((p.x + offset) / brick_width));
    float x = (p.x + offset) - brick_width * float(brick);
    float y = p.y - row_height * float(row);
    float tint = clamp(sn_brick_noise((uint(row) << 16) + uint(brick & 0xFFFF)) + shift, 0.0, 1.0);
    float edge = min(min(x, y), min(brick_width - x, row_height - y));
    float mortar = 0.0;
    if (edge < mortar_size) {
        if (mortar_smooth == 0.0) {
            mortar = 1.0;
        } else {
            float f = clamp((1.0 - edge / mortar_size) / mortar_smooth, 0.0, 1.0);
            mortar = f * f * (3.0 - 2.0 * f);
        }
    }
    vec3 brick_color = mortar != 1.0 ? mix(color1, color2, tint) : color1;
    color = brick_color * (1.0 - mortar) + mortar_color * mortar;
    fac = mortar;
}"""


@shader_node(
    id="brick_texture",
    blender="ShaderNodeTexBrick",
    label="Brick Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("Color1", COLOR, (0.8, 0.8, 0.8)),
        In("Color2", COLOR, (0.2, 0.2, 0.2)),
        In("Mortar", COLOR, (0.0, 0.0, 0.0)),
        In("Scale", FLOAT, 5.0),
        In("Mortar Size", FLOAT, 0.02),
        In("Mortar Smooth", FLOAT, 0.1),
        In("Bias", FLOAT, 0.0),
        In("Brick Width", FLOAT, 0.5),
        In("Row Height", FLOAT, 0.25),
    ],
    properties=(In("offset", FLOAT, 0.5), In("squash", FLOAT, 1.0)),
    outputs=[Out("Color", COLOR), Out("Fac", FLOAT)],
    menus=[Menu("offset_frequency", FREQUENCIES), Menu("squash_frequency", FREQUENCIES)],
    glsl=GLSL,
)
def brick_texture(
    offset_frequency, squash_frequency, v, color1, color2, mortar_color, scale, size, smooth,
    bias, width, height, offset_amount, squash_amount,
):  # fmt: skip
    p = (v * scale[:, None]).astype(np.float32).astype(np.float64)
    row = np.floor(p[:, 1] / height).astype(np.int64)
    offset = np.zeros(len(p))
    if offset_frequency and squash_frequency:
        width = np.where(np.abs(row) % squash_frequency != 0, width, width * squash_amount)
        offset = np.where(np.abs(row) % offset_frequency != 0, 0.0, width * offset_amount)
    brick = np.floor((p[:, 0] + offset) / width).astype(np.int64)
    x = (p[:, 0] + offset) - width * brick
    y = p[:, 1] - height * row
    word = ((row << 16) + (brick & 0xFFFF)) & 0xFFFFFFFF
    tint = np.clip(brick_noise(word.astype(np.uint64)) + bias, 0.0, 1.0)
    edge = np.minimum(np.minimum(x, y), np.minimum(width - x, height - y))
    f = np.clip(
        (1.0 - edge / np.where(size != 0.0, size, 1.0)) / np.where(smooth != 0, smooth, 1), 0, 1
    )
    soft = np.where(smooth == 0.0, 1.0, f * f * (3.0 - 2.0 * f))
    mortar = np.where(edge < size, soft, 0.0)
    mixed = color1 + (color2 - color1) * tint[:, None]
    brick_colour = np.where((mortar != 1.0)[:, None], mixed, color1)
    colour = brick_colour * (1.0 - mortar[:, None]) + mortar_color * mortar[:, None]
    return colour, mortar


def brick_noise(n):
    m31 = np.uint64(0x7FFFFFFF)
    m32 = np.uint64(0xFFFFFFFF)
    n = (n + np.uint64(1013)) & m31
    n = (n >> np.uint64(13)) ^ n
    inner = (((n * n) & m32) * np.uint64(60493) + np.uint64(19990303)) & m32
    nn = ((n * inner) & m32) + np.uint64(1376312589)
    return 0.5 * ((nn & m31).astype(np.float64) / 1073741824.0)
