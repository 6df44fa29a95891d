"""Mix Shader. Path tracing takes one of the two shaders at each shading point, the second with
probability Fac: an unbiased estimate of Cycles' mixture of the two, a glass and a diffuse
included. The Direct integrator and the probe blend the shaders' values, as the material pass
blends bodies: the lobes are linear in colour, metallic, specular, transmission and emission,
so those mix as Blender mixes the shaders; roughness and IOR are blended as values."""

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
    if (sdf_closure_sample >= 0.0) {  // path tracing: one of the two (prelude.glsl)
        bool second = sdf_closure_sample < t;
        sdf_closure_sample = second ? sdf_closure_sample / max(t, 1e-30)
                                    : (sdf_closure_sample - t) / max(1.0 - t, 1e-30);
        bsdf = second ? b : a;
    } else {
        bsdf = sdf_add_material(sdf_scaled_material(a, 1.0 - t), b, t);
    }
}""",
)
def mix_shader(fac, a, b):
    t = saturate(fac)
    return {
        k: a[k] * (1.0 - t).reshape((-1,) + (1,) * (a[k].ndim - 1))
        + b[k] * t.reshape((-1,) + (1,) * (b[k].ndim - 1))
        for k in a
    }
