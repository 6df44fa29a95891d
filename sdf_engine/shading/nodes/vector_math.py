"""Vector Math: every operation of Blender's node, with its guards (a division by zero is 0, a
zero vector normalises to 0, ...). Dot Product, Distance and Length give the Value output,
the others the Vector output (the other output is 0)."""

import numpy as np

from ..types import FLOAT, VECTOR, In, Menu, Out, glsl_library, shader_node

OPERATIONS = (
    "ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT", "PROJECT",
    "REFLECT", "REFRACT", "FACEFORWARD", "DOT_PRODUCT", "DISTANCE", "LENGTH", "SCALE",
    "NORMALIZE", "ABSOLUTE", "POWER", "SIGN", "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION",
    "MODULO", "WRAP", "SNAP", "SINE", "COSINE", "TANGENT",
)  # fmt: skip
OP = {name: i for i, name in enumerate(OPERATIONS)}
VALUE_OPS = (OP["DOT_PRODUCT"], OP["DISTANCE"], OP["LENGTH"])


def _each(f: str, *args: str) -> str:
    """`f` of each axis of the vectors named in args."""
    return "vec3(" + ", ".join(f"{f}({', '.join(a + '.' + x for a in args)})" for x in "xyz") + ")"


# Each operation's Vector (or, for VALUE_OPS, Value) of a, b, c and scale.
EXPRESSIONS = (
    "a + b", "a - b", "a * b", "sn_divided3(a, b)", "a * b + c", "cross(a, b)",
    "sn_project(a, b)", "a - 2.0 * dot(sn_normalized(b), a) * sn_normalized(b)",
    "sn_refract(a, b, scale)", "dot(c, b) < 0.0 ? a : -a", "dot(a, b)", "distance(a, b)",
    "length(a)", "a * scale", "sn_normalized(a)", "abs(a)", _each("sn_power", "a", "b"),
    "sign(a)", "min(a, b)", "max(a, b)", "floor(a)", "ceil(a)", "a - floor(a)",
    _each("sn_fmod", "a", "b"), _each("sn_wrap", "a", "b", "c"),
    "floor(sn_divided3(a, b)) * b", "sin(a)", "cos(a)", "tan(a)",
)  # fmt: skip
assert len(EXPRESSIONS) == len(OPERATIONS)


def _glsl(op: int) -> str:
    vector, value = ("vec3(0.0)", EXPRESSIONS[op]) if op in VALUE_OPS else (EXPRESSIONS[op], "0.0")
    return f"""
void sn_vector_math_{op}(vec3 a, vec3 b, vec3 c, float scale, out vec3 vector, out float value) {{
    vector = {vector};
    value = {value};
}}"""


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
    libraries=(
        glsl_library(
            "vector_math",
            """
vec3 sn_divided3(vec3 a, vec3 b) {
    return vec3(sn_divided(a.x, b.x), sn_divided(a.y, b.y), sn_divided(a.z, b.z));
}

vec3 sn_normalized(vec3 a) {
    float l = length(a);
    return l != 0.0 ? a / l : vec3(0.0);
}

vec3 sn_project(vec3 a, vec3 b) {
    float l2 = dot(b, b);
    return l2 != 0.0 ? (dot(a, b) / l2) * b : vec3(0.0);
}

vec3 sn_refract(vec3 a, vec3 b, float eta) {
    vec3 n = sn_normalized(b);
    float d = dot(n, a);
    float k = 1.0 - eta * eta * (1.0 - d * d);
    return k < 0.0 ? vec3(0.0) : eta * a - (eta * d + sqrt(k)) * n;
}""",
            requires=("math",),
        ),
    ),
    glsl=_glsl,
    per_menus=True,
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
