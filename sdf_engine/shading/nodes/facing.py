"""Fresnel and Layer Weight: how the surface faces the viewer, from the shading normal (or a
linked Normal) and the direction back along the ray, as Cycles weighs them: the dielectric
Fresnel reflectance at an IOR (the inverse from inside a body), and the Layer Weight's
Fresnel and Facing blends."""

import numpy as np

from ..types import FLOAT, NORMAL, VECTOR, In, Out, glsl_library, shader_node

FRESNEL = glsl_library(
    "fresnel",
    """
// the unpolarised reflectance of a dielectric of relative IOR eta at the cosine cosi
float sn_fresnel_dielectric(float cosi, float eta) {
    float c = abs(cosi);
    float g = eta * eta - 1.0 + c * c;
    if (g <= 0.0) return 1.0;  // total internal reflection
    g = sqrt(g);
    float a = (g - c) / (g + c);
    float b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    return 0.5 * a * a * (1.0 + b * b);
}""",
)


def fresnel_dielectric(cosi, eta):
    c = np.abs(cosi)
    g = eta * eta - 1.0 + c * c
    root = np.sqrt(np.maximum(g, 0.0))
    with np.errstate(all="ignore"):
        a = (root - c) / (root + c)
        b = (c * (root + c) - 1.0) / (c * (root - c) + 1.0)
        f = 0.5 * a * a * (1.0 + b * b)
    return np.where(g > 0.0, f, 1.0)


@shader_node(
    id="fresnel",
    blender="ShaderNodeFresnel",
    label="Fresnel",
    shading=True,
    inputs=[In("IOR", FLOAT, 1.5), In("Normal", VECTOR, implicit=NORMAL)],
    outputs=[Out("Fac", FLOAT)],
    libraries=(FRESNEL,),
    glsl="""
void sn_fresnel(float ior, vec3 normal, out float fac) {
    float eta = max(ior, 1e-5);
    eta = sdf_shading_backfacing > 0.5 ? 1.0 / eta : eta;
    fac = sn_fresnel_dielectric(dot(sdf_shading_incoming, normal), eta);
}""",
)
def fresnel(shading_normal, incoming, backfacing, ior, normal):
    eta = np.maximum(ior, 1e-5)
    eta = np.where(backfacing > 0.5, 1.0 / eta, eta)
    return fresnel_dielectric((incoming * normal).sum(-1), eta)


@shader_node(
    id="layer_weight",
    blender="ShaderNodeLayerWeight",
    label="Layer Weight",
    shading=True,
    inputs=[In("Blend", FLOAT, 0.5), In("Normal", VECTOR, implicit=NORMAL)],
    outputs=[Out("Fresnel", FLOAT), Out("Facing", FLOAT)],
    libraries=(FRESNEL,),
    glsl="""
void sn_layer_weight(float blend, vec3 normal, out float fresnel, out float facing) {
    float cosi = dot(sdf_shading_incoming, normal);
    float eta = max(1.0 - blend, 1e-5);
    eta = sdf_shading_backfacing > 0.5 ? eta : 1.0 / eta;
    fresnel = sn_fresnel_dielectric(cosi, eta);
    facing = abs(cosi);
    if (blend != 0.5) {
        float b = clamp(blend, 0.0, 1.0 - 1e-5);
        facing = pow(facing, b < 0.5 ? 2.0 * b : 0.5 / (1.0 - b));
    }
    facing = 1.0 - facing;
}""",
)
def layer_weight(shading_normal, incoming, backfacing, blend, normal):
    cosi = (incoming * normal).sum(-1)
    eta = np.maximum(1.0 - blend, 1e-5)
    eta = np.where(backfacing > 0.5, eta, 1.0 / eta)
    b = np.clip(blend, 0.0, 1.0 - 1e-5)
    exponent = np.where(b < 0.5, 2.0 * b, 0.5 / (1.0 - b))
    facing = np.where(blend != 0.5, np.abs(cosi) ** exponent, np.abs(cosi))
    return fresnel_dielectric(cosi, eta), 1.0 - facing
