"""Mix Shader: the two shaders' values blended by Fac, as the material pass blends bodies. The
lobes are linear in colour, metallic, specular, transmission and emission, so those mix as
Blender mixes the shaders; roughness and IOR are blended as values."""

from ..types import CLOSURE, FLOAT, In, Out, shader_node
from ._np import saturate


@shader_node(
    id="mix_shader",
    blender="ShaderNodeMixShader",
    label="Mix Shader",
    inputs=[In("Fac", FLOAT, 0.5), In("Shader", CLOSURE), In("Shader_001", CLOSURE)],
    outputs=[Out("Shader", CLOSURE)],
    glsl="""
void sn_mix_shader(float fac, SdfMaterial a, SdfMaterial b, out SdfMaterial bsdf) {
    float t = clamp(fac, 0.0, 1.0);
    bsdf = sdf_add_material(sdf_scaled_material(a, 1.0 - t), b, t);
}""",
)
def mix_shader(fac, a, b):
    t = saturate(fac)
    return {
        k: a[k] * (1.0 - t).reshape((-1,) + (1,) * (a[k].ndim - 1))
        + b[k] * t.reshape((-1,) + (1,) * (b[k].ndim - 1))
        for k in a
    }
