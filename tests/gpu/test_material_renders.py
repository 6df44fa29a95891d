"""Whole Blender materials rendered: the same Shader Editor material on a body and on a mesh
that meshes it closely (a 192 x 96 UV sphere), path traced by the engine and by Cycles with the
same bounces, clamps and pixel filter, in the same light. Where test_blender_materials.py
checks each node at points, this checks what an artist sees: a texture's colour through the
integrator, a roughness map, a mix of glass and diffuse."""

import sys

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine.ir import node
from support import ROOT, render_passes

sys.path.insert(0, str(ROOT))
from bench import light_scenes  # noqa: E402

SIZE = (64, 48)
SAMPLES = 1024
CENTRE, RADIUS = (0.0, 0.0, 0.8), 0.8


def _noise_ramp(t, bsdf):
    noise, ramp = t.nodes.new("ShaderNodeTexNoise"), t.nodes.new("ShaderNodeValToRGB")
    noise.inputs["Scale"].default_value = 3.0
    t.links.new(_generated(t), noise.inputs["Vector"])
    ramp.color_ramp.elements[0].color = (0.8, 0.15, 0.05, 1.0)
    ramp.color_ramp.elements[1].color = (0.1, 0.5, 0.9, 1.0)
    ramp.color_ramp.elements[0].position, ramp.color_ramp.elements[1].position = 0.35, 0.65
    t.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    t.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])


def _voronoi_roughness(t, bsdf):
    voronoi = t.nodes.new("ShaderNodeTexVoronoi")
    voronoi.inputs["Scale"].default_value = 4.0
    t.links.new(_generated(t), voronoi.inputs["Vector"])
    t.links.new(voronoi.outputs["Distance"], bsdf.inputs["Roughness"])
    bsdf.inputs["Base Color"].default_value = (0.9, 0.6, 0.2, 1.0)


def _image_box(t, bsdf):
    image = bpy.data.images.new("Cells", 8, 8)
    rng = np.random.default_rng(2)
    pixels = np.ones((8, 8, 4), np.float32)
    pixels[..., :3] = rng.uniform(0.05, 0.95, (8, 8, 3))
    image.pixels.foreach_set(pixels.ravel())
    image.pack()
    texture = t.nodes.new("ShaderNodeTexImage")
    texture.image, texture.projection, texture.projection_blend = image, 'BOX', 0.2
    texture.interpolation = 'Closest'  # (crisp cells: an edge moved is a clear difference)
    t.links.new(_generated(t), texture.inputs["Vector"])
    t.links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])


def _glass_and_diffuse(t, bsdf):
    output = next(n for n in t.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    glass, diffuse = t.nodes.new("ShaderNodeBsdfGlass"), t.nodes.new("ShaderNodeBsdfDiffuse")
    glass.inputs["IOR"].default_value = 1.45
    glass.inputs["Roughness"].default_value = 0.0
    diffuse.inputs["Color"].default_value = (0.2, 0.7, 0.3, 1.0)
    mix = t.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.4
    t.links.new(glass.outputs[0], mix.inputs[1])
    t.links.new(diffuse.outputs[0], mix.inputs[2])
    t.links.new(mix.outputs[0], output.inputs["Surface"])
    t.nodes.remove(bsdf)


def _generated(t):
    return t.nodes.new("ShaderNodeTexCoord").outputs["Generated"]


MATERIALS = {
    "noise_ramp_base_color": _noise_ramp,
    "voronoi_roughness": _voronoi_roughness,
    "image_box_base_color": _image_box,
    "glass_mixed_with_diffuse": _glass_and_diffuse,
}


def _scene(build):
    """The outdoor light (a sun, a sky) on a textured sphere over a grey floor, both engines'."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    b = light_scenes.Builder(scene)
    b.floor((0.5, 0.5, 0.5), roughness=0.7)
    material = bpy.data.materials.new("Look")
    if material.node_tree is None:
        material.use_nodes = True
    t = material.node_tree
    build(t, next(n for n in t.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"))
    # (the Material below the Transform: Generated and Object in the sphere's own space, as
    # the mesh object's are)
    b.bodies.append(
        node("transform", node("material", node("sphere", radius=RADIUS)), location=CENTRE)
    )
    bpy.ops.mesh.primitive_uv_sphere_add(segments=192, ring_count=96, radius=RADIUS,
                                         location=CENTRE)  # fmt: skip
    b._mesh(bpy.context.object, material)
    light_scenes._camera(scene, (0.0, -3.6, 1.6), (0.0, 0.0, 0.7))
    light_scenes._light(scene, 'SUN', rotation=(0.7, 0.0, 0.5), energy=3.0, angle=0.1)
    light_scenes._world(scene, (0.3, 0.35, 0.45))
    b.finish()
    sphere = [n for n in scene.sdf.node_tree.nodes if n.bl_idname == "SDFNodeMaterial"][-1]
    sphere.blender_material = material
    from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID

    scene.render.engine = ENGINE_ID
    scene.sdf.integrator = 'PATH'
    scene.sdf.samples = SAMPLES
    scene.sdf.texture_filter = False  # (Cycles reads texels; the comparison is of the look)
    return scene


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_a_blender_material_path_traced_matches_cycles(name, tmp_path):
    scene = _scene(MATERIALS[name])
    ours = render_passes(scene, tmp_path / "ours.exr")["Combined"]
    light_scenes.use_cycles(scene, SAMPLES)
    theirs = render_passes(scene, tmp_path / "cycles.exr")["Combined"]
    brightness = ours[..., :3].mean() / theirs[..., :3].mean()
    psnr = light_scenes.psnr(ours, theirs)
    if abs(brightness - 1.0) > 0.02 or psnr < 33.0:
        from support import save_failure

        folder = save_failure(f"material_render_{name}", {"ours": ours, "cycles": theirs})
        pytest.fail(f"{name}: brightness {brightness:.4f}, PSNR {psnr:.1f} dB; see {folder}")
