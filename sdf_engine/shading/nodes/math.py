"""Math: every operation of Blender's Math node, with its guards (a division by zero is 0, the
square root of a negative number 0, ...), and Clamp to [0, 1]."""

import numpy as np

from ..types import FLOAT, In, Menu, Out, glsl_library, shader_node

OPERATIONS = (
    "ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "POWER", "LOGARITHM", "SQRT",
    "INVERSE_SQRT", "ABSOLUTE", "EXPONENT", "MINIMUM", "MAXIMUM", "LESS_THAN", "GREATER_THAN",
    "SIGN", "COMPARE", "SMOOTH_MIN", "SMOOTH_MAX", "ROUND", "FLOOR", "CEIL", "TRUNC", "FRACT",
    "MODULO", "FLOORED_MODULO", "WRAP", "SNAP", "PINGPONG", "SINE", "COSINE", "TANGENT",
    "ARCSINE", "ARCCOSINE", "ARCTANGENT", "ARCTAN2", "SINH", "COSH", "TANH", "RADIANS",
    "DEGREES",
)  # fmt: skip
OP = {name: i for i, name in enumerate(OPERATIONS)}
# Each operation's value of a, b and c, guarded as Blender guards it.
EXPRESSIONS = (
    "a + b", "a - b", "a * b", "sn_divided(a, b)", "a * b + c", "sn_power(a, b)",
    "(a > 0.0 && b > 0.0) ? sn_divided(log(a), log(b)) : 0.0",
    "a > 0.0 ? sqrt(a) : 0.0", "a > 0.0 ? 1.0 / sqrt(a) : 0.0", "abs(a)", "exp(a)",
    "min(a, b)", "max(a, b)", "a < b ? 1.0 : 0.0", "a > b ? 1.0 : 0.0", "sign(a)",
    "abs(a - b) <= max(c, 1e-5) ? 1.0 : 0.0", "sn_smooth_min(a, b, c)",
    "-sn_smooth_min(-a, -b, c)", "floor(a + 0.5)", "floor(a)", "ceil(a)",
    "a >= 0.0 ? floor(a) : ceil(a)", "a - floor(a)", "sn_fmod(a, b)",
    "b != 0.0 ? a - floor(a / b) * b : 0.0", "sn_wrap(a, b, c)", "floor(sn_divided(a, b)) * b",
    "sn_pingpong(a, b)", "sin(a)", "cos(a)", "tan(a)", "asin(clamp(a, -1.0, 1.0))",
    "acos(clamp(a, -1.0, 1.0))", "atan(a)", "atan(a, b)", "sinh(a)", "cosh(a)", "tanh(a)",
    "a * (SDF_PI / 180.0)", "a * (180.0 / SDF_PI)",
)  # fmt: skip
assert len(EXPRESSIONS) == len(OPERATIONS)


def _glsl(op: int, use_clamp: int) -> str:
    value = EXPRESSIONS[op]
    if use_clamp:
        value = f"clamp({value}, 0.0, 1.0)"
    return f"""
void sn_math_{op}_{use_clamp}(float a, float b, float c, out float value) {{
    value = {value};
}}"""


@shader_node(
    id="math",
    blender="ShaderNodeMath",
    label="Math",
    inputs=[In("Value", FLOAT, 0.5), In("Value_001", FLOAT, 0.5), In("Value_002", FLOAT, 0.5)],
    outputs=[Out("Value", FLOAT)],
    menus=[Menu("operation", OPERATIONS), Menu("use_clamp")],
    libraries=(
        glsl_library(
            "math",
            """
float sn_divided(float a, float b) {
    return b != 0.0 ? a / b : 0.0;
}

float sn_smooth_min(float a, float b, float c) {
    if (c == 0.0) {
        return min(a, b);
    }
    float h = max(c - abs(a - b), 0.0) / c;
    return min(a, b) - h * h * h * c / 6.0;
}

// a^b where it is real: a negative base takes whole exponents only
float sn_power(float a, float b) {
    if (b == 0.0) {
        return 1.0;
    }
    if (a < 0.0) {
        if (b != floor(b)) {
            return 0.0;
        }
        float r = pow(-a, b);
        return mod(b, 2.0) == 0.0 ? r : -r;
    }
    return a == 0.0 ? 0.0 : pow(a, b);
}

// C's fmod: the sign of a
float sn_fmod(float a, float b) {
    if (b == 0.0) return 0.0;
    float t = a / b;
    return a - b * (t >= 0.0 ? floor(t) : ceil(t));
}

// a wrapped into [c, b)
float sn_wrap(float a, float b, float c) {
    float range = b - c;
    return range != 0.0 ? a - range * floor((a - c) / range) : c;
}

float sn_pingpong(float a, float b) {
    if (b == 0.0) return 0.0;
    float t = (a - b) / (b * 2.0);
    return abs((t - floor(t)) * b * 2.0 - b);
}""",
        ),
    ),
    glsl=_glsl,
    per_menus=True,
)
def math_node(op, use_clamp, a, b, c):
    with np.errstate(all="ignore"):
        value = _of(op, a, b, c)
    value = np.asarray(value, dtype=np.float64) + np.zeros_like(a)
    return np.clip(value, 0.0, 1.0) if use_clamp else value


def divided(a, b):
    return np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), 0.0)


def smooth_min(a, b, c):
    h = np.maximum(c - np.abs(a - b), 0.0) / np.where(c != 0.0, c, 1.0)
    return np.where(c != 0.0, np.minimum(a, b) - h**3 * c / 6.0, np.minimum(a, b))


def power(a, b):
    whole = b == np.floor(b)
    negative = np.where(np.mod(b, 2.0) == 0.0, 1.0, -1.0) * np.abs(a) ** b
    out = np.where(a < 0.0, np.where(whole, negative, 0.0), np.where(a == 0.0, 0.0, np.abs(a) ** b))
    return np.where(b == 0.0, 1.0, out)


def _of(op, a, b, c):
    """The operation's value, each guarded as the GLSL above (lazily: only the chosen one)."""

    def logarithm():
        ok = (a > 0.0) & (b > 0.0)
        return np.where(
            ok, divided(np.log(np.where(ok, a, 1.0)), np.log(np.where(ok, b, 2.0))), 0.0
        )

    def modulo():
        return np.where(b != 0.0, np.fmod(a, np.where(b != 0.0, b, 1.0)), 0.0)

    def floored_modulo():
        return np.where(b != 0.0, a - np.floor(a / np.where(b != 0.0, b, 1.0)) * b, 0.0)

    def wrap():
        r = b - c
        return np.where(r != 0.0, a - r * np.floor((a - c) / np.where(r != 0.0, r, 1.0)), c)

    def pingpong():
        t = (a - b) / np.where(b != 0.0, b * 2.0, 1.0)
        return np.where(b != 0.0, np.abs((t - np.floor(t)) * b * 2.0 - b), 0.0)

    table = {
        "ADD": lambda: a + b,
        "SUBTRACT": lambda: a - b,
        "MULTIPLY": lambda: a * b,
        "DIVIDE": lambda: divided(a, b),
        "MULTIPLY_ADD": lambda: a * b + c,
        "POWER": lambda: power(a, b),
        "LOGARITHM": logarithm,
        "SQRT": lambda: np.where(a > 0.0, np.sqrt(np.maximum(a, 0.0)), 0.0),
        "INVERSE_SQRT": lambda: np.where(a > 0.0, 1.0 / np.sqrt(np.where(a > 0.0, a, 1.0)), 0.0),
        "ABSOLUTE": lambda: np.abs(a),
        "EXPONENT": lambda: np.exp(a),
        "MINIMUM": lambda: np.minimum(a, b),
        "MAXIMUM": lambda: np.maximum(a, b),
        "LESS_THAN": lambda: (a < b).astype(np.float64),
        "GREATER_THAN": lambda: (a > b).astype(np.float64),
        "SIGN": lambda: np.sign(a),
        "COMPARE": lambda: (np.abs(a - b) <= np.maximum(c, 1e-5)).astype(np.float64),
        "SMOOTH_MIN": lambda: smooth_min(a, b, c),
        "SMOOTH_MAX": lambda: -smooth_min(-a, -b, c),
        "ROUND": lambda: np.floor(a + 0.5),
        "FLOOR": lambda: np.floor(a),
        "CEIL": lambda: np.ceil(a),
        "TRUNC": lambda: np.where(a >= 0.0, np.floor(a), np.ceil(a)),
        "FRACT": lambda: a - np.floor(a),
        "MODULO": modulo,
        "FLOORED_MODULO": floored_modulo,
        "WRAP": wrap,
        "SNAP": lambda: np.floor(divided(a, b)) * b,
        "PINGPONG": pingpong,
        "SINE": lambda: np.sin(a),
        "COSINE": lambda: np.cos(a),
        "TANGENT": lambda: np.tan(a),
        "ARCSINE": lambda: np.arcsin(np.clip(a, -1.0, 1.0)),
        "ARCCOSINE": lambda: np.arccos(np.clip(a, -1.0, 1.0)),
        "ARCTANGENT": lambda: np.arctan(a),
        "ARCTAN2": lambda: np.arctan2(a, b),
        "SINH": lambda: np.sinh(a),
        "COSH": lambda: np.cosh(a),
        "TANH": lambda: np.tanh(a),
        "RADIANS": lambda: a * (np.pi / 180.0),
        "DEGREES": lambda: a * (180.0 / np.pi),
    }
    return table[OPERATIONS[op]]()
