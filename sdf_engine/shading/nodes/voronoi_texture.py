"""Voronoi Texture (3D, one octave): the distance to the nearest (F1), the second nearest (F2)
or a smooth blend of the nearest (Smooth F1) feature points, one a cell jittered by Blender's
hash of the cell (PCG 3D), in each of its four metrics; Distance to Edge and N-Sphere Radius;
Normalize. Detail above 0 (the fractal sum of octaves) is named in a warning and left out."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, glsl_library, shader_node
from .white_noise import FLOAT3, hash_float3

FEATURES = ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE", "N_SPHERE_RADIUS")
METRICS = ("EUCLIDEAN", "MANHATTAN", "CHEBYCHEV", "MINKOWSKI")
CELLS = tuple((i, j, k) for k in (-1, 0, 1) for j in (-1, 0, 1) for i in (-1, 0, 1))
WIDE = tuple((i, j, k) for k in range(-2, 3) for j in range(-2, 3) for i in range(-2, 3))

VORONOI = glsl_library(
    "voronoi",
    """
// Blender's hash of a cell: three numbers in [0, 1]. Since 5.0 the PCG 3D hash of its whole
// coordinates as signed integers; before, lookup3 of their float bits (as White Noise's).
vec3 sn_cell_hash_pcg(vec3 cell) {
    uvec3 v = uvec3(ivec3(cell)) * 1664525u + 1013904223u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v ^= uvec3(ivec3(v) >> 16);
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    return vec3(v & uvec3(0x7FFFFFFFu)) * (1.0 / 2147483647.0);
}

vec3 sn_cell_hash_lookup3(vec3 cell) {
    return sn_hash_float3(cell);
}

float sn_voronoi_distance(int metric, vec3 a, vec3 b, float exponent) {
    vec3 d = abs(a - b);
    if (metric == 1) return d.x + d.y + d.z;
    if (metric == 2) return max(max(d.x, d.y), d.z);
    if (metric == 3) {
        return pow(pow(d.x, exponent) + pow(d.y, exponent) + pow(d.z, exponent), 1.0 / exponent);
    }
    return length(a - b);
}""",
    requires=(FLOAT3,),
)

# The 27 cells around the point's, in Cycles' order (which decides between equal distances)
_EACH_CELL = (
    "for (int k = -1; k <= 1; k++) for (int j = -1; j <= 1; j++) for (int i = -1; i <= 1; i++)"
)
# Each feature's loops over the cells around the point's (EACH_CELL), setting distance, color,
# position (in cell units, from the cell's corner) and radius; `metric`, `exponent`,
# `randomness` and `smoothness` are in scope.
_LOOPS = {
    0: """
    dist = 8.0;
    vec3 target = vec3(0.0);
    EACH_CELL {
        vec3 offset = vec3(i, j, k);
        vec3 point = offset + sn_cell_hash(cell + offset) * randomness;
        float d = sn_voronoi_distance(metric, point, local, exponent);
        if (d < dist) {
            dist = d;
            target = offset;
            position = point;
        }
    }
    color = sn_cell_hash(cell + target);""",
    1: """
    dist = 8.0;
    float first = 8.0;
    vec3 near = vec3(0.0), near_point = vec3(0.0), second = vec3(0.0);
    EACH_CELL {
        vec3 offset = vec3(i, j, k);
        vec3 point = offset + sn_cell_hash(cell + offset) * randomness;
        float d = sn_voronoi_distance(metric, point, local, exponent);
        if (d < first) {
            dist = first;
            second = near;
            position = near_point;
            first = d;
            near = offset;
            near_point = point;
        } else if (d < dist) {
            dist = d;
            second = offset;
            position = point;
        }
    }
    color = sn_cell_hash(cell + second);""",
    2: """
    dist = 8.0;
    for (int k = -2; k <= 2; k++) for (int j = -2; j <= 2; j++) for (int i = -2; i <= 2; i++) {
        vec3 offset = vec3(i, j, k);
        vec3 point = offset + sn_cell_hash(cell + offset) * randomness;
        float d = sn_voronoi_distance(metric, point, local, exponent);
        float h = smoothstep(0.0, 1.0, 0.5 + 0.5 * (dist - d) / smoothness);
        float correction = smoothness * h * (1.0 - h);
        dist = mix(dist, d, h) - correction;
        correction /= 1.0 + 3.0 * smoothness;
        color = mix(color, sn_cell_hash(cell + offset), h) - correction;
        position = mix(position, point, h) - correction;
    }""",
    3: """
    float nearest = 8.0;
    vec3 closest = vec3(0.0);
    EACH_CELL {
        vec3 offset = vec3(i, j, k);
        vec3 to_point = offset + sn_cell_hash(cell + offset) * randomness - local;
        float d = dot(to_point, to_point);
        if (d < nearest) {
            nearest = d;
            closest = to_point;
        }
    }
    dist = 8.0;
    EACH_CELL {
        vec3 offset = vec3(i, j, k);
        vec3 to_point = offset + sn_cell_hash(cell + offset) * randomness - local;
        vec3 across = to_point - closest;
        if (dot(across, across) > 0.0001) {
            dist = min(dist, dot((closest + to_point) / 2.0, normalize(across)));
        }
    }""",
    4: """
    float nearest = 8.0;
    vec3 closest = vec3(0.0), closest_offset = vec3(0.0);
    EACH_CELL {
        vec3 offset = vec3(i, j, k);
        vec3 point = offset + sn_cell_hash(cell + offset) * randomness;
        float d = distance(point, local);
        if (d < nearest) {
            nearest = d;
            closest = point;
            closest_offset = offset;
        }
    }
    nearest = 8.0;
    vec3 next = vec3(0.0);
    EACH_CELL {
        if (i == 0 && j == 0 && k == 0) continue;
        vec3 offset = vec3(i, j, k) + closest_offset;
        vec3 point = offset + sn_cell_hash(cell + offset) * randomness;
        float d = distance(closest, point);
        if (d < nearest) {
            nearest = d;
            next = point;
        }
    }
    radius = distance(next, closest) / 2.0;""",
}


HASHES = ("lookup3", "pcg")


def _glsl(dimensions: int, feature: int, metric: int, normalize: int, cell_hash: int) -> str:
    scaled = feature < 3 and normalize
    finish = ""
    if scaled:  # by the largest distance a point of the cell can have
        top = "2.0 * " if feature == 1 else ""
        finish = f"""
    float reach = 0.5 + 0.5 * randomness;
    dist /= {top}sn_voronoi_distance(metric, vec3(0.0), vec3(reach), exponent);"""
    if feature == 3 and normalize:
        finish = "\n    dist /= 0.5 + 0.5 * randomness;"
    loop = _LOOPS[feature].replace("sn_cell_hash", "sn_cell_hash_" + HASHES[cell_hash])
    loop = loop.replace("EACH_CELL", _EACH_CELL)
    position = ""
    if feature < 3:
        position = "\n    position = scale != 0.0 ? (position + cell) / scale : vec3(0.0);"
    return f"""
void sn_voronoi_texture_{dimensions}_{feature}_{metric}_{normalize}_{cell_hash}(
        vec3 v, float scale, float smoothness, float exponent, float randomness,
        out float dist, out vec3 color, out vec3 position, out float radius) {{
    const int metric = {metric};
    smoothness = clamp(smoothness / 2.0, 0.0, 0.5);
    randomness = clamp(randomness, 0.0, 1.0);
    vec3 p = v * scale;
    vec3 cell = floor(p);
    vec3 local = p - cell;
    dist = 0.0;
    color = vec3(0.0);
    position = vec3(0.0);
    radius = 0.0;{loop}{position}{finish}
}}"""


@shader_node(
    id="voronoi_texture",
    blender="ShaderNodeTexVoronoi",
    label="Voronoi Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("Scale", FLOAT, 5.0),
        In("Smoothness", FLOAT, 1.0),
        In("Exponent", FLOAT, 0.5),
        In("Randomness", FLOAT, 1.0),
    ],
    outputs=[
        Out("Distance", FLOAT),
        Out("Color", COLOR),
        Out("Position", VECTOR),
        Out("Radius", FLOAT),
    ],
    menus=[
        Menu("voronoi_dimensions", ("1D", "2D", "3D", "4D"), ("3D",)),
        Menu("feature", FEATURES),
        Menu("distance", METRICS),
        Menu("normalize"),
        Menu("cell_hash", HASHES, versions=((5, 0),)),
    ],
    ignored=(("Detail", 0.0),),  # the fractal sum of octaves: not yet
    libraries=(VORONOI,),
    glsl=_glsl,
    per_menus=True,
)
def voronoi_texture(
    dimensions, feature, metric, normalize, hashed, v, scale, smooth, exponent, rand
):
    n = len(v)
    smooth = np.clip(smooth / 2.0, 0.0, 0.5)[:, None]
    rand = np.clip(rand, 0.0, 1.0)[:, None]
    e = exponent[:, None]
    p = (v * scale[:, None]).astype(np.float32).astype(np.float64)
    cell = np.floor(p)
    local = p - cell

    def metric_of(a, b):
        d = np.abs(a - b)
        if metric == 1:
            return d.sum(-1)
        if metric == 2:
            return d.max(-1)
        if metric == 3:
            with np.errstate(all="ignore"):
                return (d**e).sum(-1) ** (1.0 / e[:, 0])
        return np.linalg.norm(a - b, axis=-1)

    cell_hash = pcg_hash if hashed else hash_float3

    def point(offset):
        return offset + cell_hash(cell + offset) * rand

    distance, radius = np.zeros(n), np.zeros(n)
    color, position = np.zeros((n, 3)), np.zeros((n, 3))
    if feature in (0, 1):
        best = [(np.full(n, 8.0), np.zeros((n, 3)), np.zeros((n, 3)))] * 2  # (d, offset, point)
        for o in CELLS:
            offset = np.broadcast_to(np.asarray(o, dtype=np.float64), (n, 3))
            q = point(offset)
            d = metric_of(q, local)
            first, second = best
            closer, between = d < first[0], (d >= first[0]) & (d < second[0])
            new_second = tuple(
                np.where(_c(closer, f), f, np.where(_c(between, x), x, s))
                for f, x, s in zip(first, (d, offset, q), second, strict=True)
            )
            new_first = tuple(
                np.where(_c(closer, x), x, f) for x, f in zip((d, offset, q), first, strict=True)
            )
            best = [new_first, new_second]
        distance, offset, position = best[feature]
        color = cell_hash(cell + offset)
    elif feature == 2:
        distance = np.full(n, 8.0)
        for o in WIDE:
            offset = np.broadcast_to(np.asarray(o, dtype=np.float64), (n, 3))
            q = point(offset)
            d = metric_of(q, local)
            h = _smoothstep(0.5 + 0.5 * (distance - d) / smooth[:, 0])
            correction = smooth[:, 0] * h * (1.0 - h)
            distance = distance + (d - distance) * h - correction
            correction = (correction / (1.0 + 3.0 * smooth[:, 0]))[:, None]
            color = color + (cell_hash(cell + offset) - color) * h[:, None] - correction
            position = position + (q - position) * h[:, None] - correction
    elif feature == 3:
        nearest, closest = np.full(n, 8.0), np.zeros((n, 3))
        for o in CELLS:
            to_point = point(np.broadcast_to(np.asarray(o, dtype=np.float64), (n, 3))) - local
            d = (to_point * to_point).sum(-1)
            closest = np.where((d < nearest)[:, None], to_point, closest)
            nearest = np.minimum(d, nearest)
        distance = np.full(n, 8.0)
        for o in CELLS:
            to_point = point(np.broadcast_to(np.asarray(o, dtype=np.float64), (n, 3))) - local
            across = to_point - closest
            length2 = (across * across).sum(-1)
            unit = across / np.sqrt(np.where(length2 > 0.0, length2, 1.0))[:, None]
            edge = (((closest + to_point) / 2.0) * unit).sum(-1)
            distance = np.where(length2 > 0.0001, np.minimum(distance, edge), distance)
        if normalize:
            distance = distance / (0.5 + 0.5 * rand[:, 0])
    else:
        nearest, closest, near = np.full(n, 8.0), np.zeros((n, 3)), np.zeros((n, 3))
        for o in CELLS:
            offset = np.broadcast_to(np.asarray(o, dtype=np.float64), (n, 3))
            q = point(offset)
            d = np.linalg.norm(q - local, axis=-1)
            closer = (d < nearest)[:, None]
            closest, near = np.where(closer, q, closest), np.where(closer, offset, near)
            nearest = np.minimum(d, nearest)
        nearest, other = np.full(n, 8.0), np.zeros((n, 3))
        for o in CELLS:
            if o == (0, 0, 0):
                continue
            offset = np.asarray(o, dtype=np.float64) + near
            q = point(offset)
            d = np.linalg.norm(closest - q, axis=-1)
            other = np.where((d < nearest)[:, None], q, other)
            nearest = np.minimum(d, nearest)
        radius = np.linalg.norm(other - closest, axis=-1) / 2.0
    if feature < 3:
        s = scale[:, None]
        position = np.where(s != 0.0, (position + cell) / np.where(s != 0.0, s, 1.0), 0.0)
        if normalize:
            reach = np.repeat(0.5 + 0.5 * rand, 3, axis=-1)
            distance = distance / ((2.0 if feature == 1 else 1.0) * metric_of(0.0 * reach, reach))
    return distance, color, position, radius


def _c(mask, like):
    """mask shaped to broadcast against `like` (a per-point value or a per-point vector)."""
    return mask[:, None] if np.ndim(like) == 2 else mask


def _smoothstep(x):
    t = np.clip(x, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def pcg_hash(cell):
    """sn_cell_hash_pcg: PCG 3D of a cell's whole coordinates, (N, 3) -> (N, 3) in [0, 1]."""
    v = cell.astype(np.int64).astype(np.int32).view(np.uint32)
    v = v * np.uint32(1664525) + np.uint32(1013904223)
    for shift in (True, False):
        x, y, z = v[:, 0].copy(), v[:, 1].copy(), v[:, 2].copy()
        x += y * z
        y += z * x
        z += x * y
        v = np.stack([x, y, z], axis=-1)
        if shift:  # (an arithmetic shift: the hash is of signed integers)
            v ^= (v.view(np.int32) >> 16).view(np.uint32)
    h = (v & np.uint32(0x7FFFFFFF)).astype(np.float32)
    return (h * (np.float32(1.0) / np.float32(0x7FFFFFFF))).astype(np.float64)
