"""Vector Math: every operation of Blender's node, with its guards (a division by zero is 0, a
zero vector normalises to 0, ...). Dot Product, Distance and Length give the Value output,
the others the Vector output (the other output is 0)."""

import numpy as np

from ..types import FLOAT, VECTOR, In, Menu, Out, shader_node

OPERATIONS = (
    "ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT", "PROJECT",
    "REFLECT", "REFRACT", "FACEFORWARD", "DOT_PRODUCT", "DISTANCE", "LENGTH", "SCALE",
    "NORMALIZE", "ABSOLUTE", "POWER", "SIGN", "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION",
    "MODULO", "WRAP", "SNAP", "SINE", "COSINE", "TANGENT",
)  # fmt: skip
OP = {name: i for i, name in enumerate(OPERATIONS)}
VALUE_OPS = (OP["DOT_PRODUCT"], OP["DISTANCE"], OP["LENGTH"])


@shader_node(
    id="vector_math",
    blender="ShaderNodeVectorMath",
    label="Vector Math",
    inputs=[
        In("Vector", VECTOR, (0.0, 0.0, 0.0)),
        In("Vector_001", VECTOR, (0.0, 0.0, 0.0)),
        In("Vector_002", VECTOR, (0.0, 0.0, 0.0)),
        In("Scale", FLOAT, 1.0),
    ],
    outputs=[Out("Vector", VECTOR), Out("Value", FLOAT)],
    menus=[Menu("operation", OPERATIONS)],
    libraries=("math",),
    glsl="""
vec3 sn_divided3(vec3 a, vec3 b) {
    return vec3(sn_divided(a.x, b.x), sn_divided(a.y, b.y), sn_divided(a.z, b.z));
}

vec3 sn_normalized(vec3 a) {
    float l = length(a);
    return l != 0.0 ? a / l : vec3(0.0);
}

float sn_fmod(float a, float b) {
    return sn_math_of(24, a, b, 0.0);
}

void sn_vector_math(int op, vec3 a, vec3 b, vec3 c, float scale, out vec3 vector,
                    out float value) {
    vector = vec3(0.0);
    value = 0.0;
    if (op == 0) vector = a + b;
    else if (op == 1) vector = a - b;
    else if (op == 2) vector = a * b;
    else if (op == 3) vector = sn_divided3(a, b);
    else if (op == 4) vector = a * b + c;
    else if (op == 5) vector = cross(a, b);
    else if (op == 6) {
        float l2 = dot(b, b);
        vector = l2 != 0.0 ? (dot(a, b) / l2) * b : vec3(0.0);
    } else if (op == 7) {
        vec3 n = sn_normalized(b);
        vector = a - 2.0 * dot(n, a) * n;
    } else if (op == 8) {
        vec3 n = sn_normalized(b);
        float d = dot(n, a);
        float k = 1.0 - scale * scale * (1.0 - d * d);
        vector = k < 0.0 ? vec3(0.0) : scale * a - (scale * d + sqrt(k)) * n;
    } else if (op == 9) vector = dot(c, b) < 0.0 ? a : -a;
    else if (op == 10) value = dot(a, b);
    else if (op == 11) value = distance(a, b);
    else if (op == 12) value = length(a);
    else if (op == 13) vector = a * scale;
    else if (op == 14) vector = sn_normalized(a);
    else if (op == 15) vector = abs(a);
    else if (op == 16) {
        vector = vec3(sn_power(a.x, b.x), sn_power(a.y, b.y), sn_power(a.z, b.z));
    } else if (op == 17) vector = sign(a);
    else if (op == 18) vector = min(a, b);
    else if (op == 19) vector = max(a, b);
    else if (op == 20) vector = floor(a);
    else if (op == 21) vector = ceil(a);
    else if (op == 22) vector = a - floor(a);
    else if (op == 23) vector = vec3(sn_fmod(a.x, b.x), sn_fmod(a.y, b.y), sn_fmod(a.z, b.z));
    else if (op == 24) {
        vector = vec3(sn_math_of(26, a.x, b.x, c.x), sn_math_of(26, a.y, b.y, c.y),
                      sn_math_of(26, a.z, b.z, c.z));
    } else if (op == 25) vector = floor(sn_divided3(a, b)) * b;
    else if (op == 26) vector = sin(a);
    else if (op == 27) vector = cos(a);
    else if (op == 28) vector = tan(a);
}""",
)
def vector_math(op, a, b, c, scale):
    from .math import OP as MATH
    from .math import math_node

    name = OPERATIONS[op]
    zero, none = np.zeros_like(a), np.zeros(len(a))

    def each(math_op, x, y, z=None):
        z = np.zeros_like(x) if z is None else z
        return np.stack(
            [math_node(MATH[math_op], 0, x[:, i], y[:, i], z[:, i]) for i in range(3)], -1
        )

    def normalized(v):
        n = np.linalg.norm(v, axis=-1, keepdims=True)
        return np.where(n != 0.0, v / np.where(n != 0.0, n, 1.0), 0.0)

    if name in ("DOT_PRODUCT", "DISTANCE", "LENGTH"):
        value = {
            "DOT_PRODUCT": lambda: np.sum(a * b, -1),
            "DISTANCE": lambda: np.linalg.norm(a - b, axis=-1),
            "LENGTH": lambda: np.linalg.norm(a, axis=-1),
        }[name]()
        return zero, value

    def project():
        l2 = np.sum(b * b, -1, keepdims=True)
        return np.where(
            l2 != 0.0, np.sum(a * b, -1, keepdims=True) / np.where(l2 != 0.0, l2, 1.0) * b, 0.0
        )

    def reflect():
        n = normalized(b)
        return a - 2.0 * np.sum(n * a, -1, keepdims=True) * n

    def refract():
        n, eta = normalized(b), scale[:, None]
        d = np.sum(n * a, -1, keepdims=True)
        k = 1.0 - eta * eta * (1.0 - d * d)
        return np.where(k < 0.0, 0.0, eta * a - (eta * d + np.sqrt(np.maximum(k, 0.0))) * n)

    vector = {
        "ADD": lambda: a + b,
        "SUBTRACT": lambda: a - b,
        "MULTIPLY": lambda: a * b,
        "DIVIDE": lambda: each("DIVIDE", a, b),
        "MULTIPLY_ADD": lambda: a * b + c,
        "CROSS_PRODUCT": lambda: np.cross(a, b),
        "PROJECT": project,
        "REFLECT": reflect,
        "REFRACT": refract,
        "FACEFORWARD": lambda: np.where(np.sum(c * b, -1, keepdims=True) < 0.0, a, -a),
        "SCALE": lambda: a * scale[:, None],
        "NORMALIZE": lambda: normalized(a),
        "ABSOLUTE": lambda: np.abs(a),
        "POWER": lambda: each("POWER", a, b),
        "SIGN": lambda: np.sign(a),
        "MINIMUM": lambda: np.minimum(a, b),
        "MAXIMUM": lambda: np.maximum(a, b),
        "FLOOR": lambda: np.floor(a),
        "CEIL": lambda: np.ceil(a),
        "FRACTION": lambda: a - np.floor(a),
        "MODULO": lambda: each("MODULO", a, b),
        "WRAP": lambda: each("WRAP", a, b, c),
        "SNAP": lambda: np.floor(each("DIVIDE", a, b)) * b,
        "SINE": lambda: np.sin(a),
        "COSINE": lambda: np.cos(a),
        "TANGENT": lambda: np.tan(a),
    }[name]()
    return vector, none
