"""Light in Blender's units, checked against Cycles rendering the same scene in the same bpy,
and the penumbra that a light's size casts."""

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine.ir import node
from support import glsl_probe, new_scene, render_passes, set_world_color

SIZE = (96, 54)
CAMERA = {"camera_location": (0.0, -7.0, 4.0), "camera_rotation": (1.05, 0.0, 0.0)}


def _diffuse_scene():
    """A white-ish diffuse sphere on a plane, pure Lambert: roughness 1, no specular."""
    surface = {"base_color": (0.8, 0.8, 0.8), "roughness": 1.0, "specular": 0.0}
    return node(
        "union",
        node("material", node("plane"), **surface),
        node(
            "material",
            node("transform", node("sphere", radius=1.0), location=(0.0, 0.0, 1.0)),
            **surface,
        ),
    )


def _set_light(scene, kind):
    sun = scene.objects["Sun"]
    if kind == 'SUN':
        sun.data.energy, sun.data.angle = 3.0, 0.0
        return
    bpy.data.objects.remove(sun)
    light = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", kind))
    light.location = (2.0, -1.5, 4.0)
    light.data.energy = 800.0
    if kind == 'AREA':
        light.data.size = 0.2
    else:
        light.data.shadow_soft_size = 0.0
    scene.collection.objects.link(light)


def _cycles(scene, path):
    """The same scene as meshes for Cycles: direct light only, no world light."""
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 64
    scene.cycles.max_bounces = 0
    scene.cycles.use_denoising = False
    material = bpy.data.materials.new("Diffuse")
    material.use_nodes = True
    bsdf = material.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    bpy.ops.mesh.primitive_plane_add(size=200)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=96, ring_count=48, radius=1.0, location=(0, 0, 1))
    bpy.ops.object.shade_smooth()
    for obj in scene.objects:
        if obj.type == 'MESH':
            obj.data.materials.append(material)
    return render_passes(scene, path)


@pytest.mark.parametrize("kind", ['SUN', 'POINT', 'AREA'])
def test_lit_area_brightness_is_within_ten_percent_of_cycles(kind, tmp_path):
    scene = new_scene(_diffuse_scene(), size=SIZE, **CAMERA)
    set_world_color(scene, (0.0, 0.0, 0.0))
    scene.sdf.ao_strength = 0.0
    scene.view_layers[0].sdf.use_pass_shadow = True
    _set_light(scene, kind)
    ours = render_passes(scene, tmp_path / "ours.exr")
    theirs = _cycles(scene, tmp_path / "cycles.exr")["Combined"][..., :3].mean(axis=-1)
    lit = ours["Shadow"][..., 0] > 0.999  # fully lit pixels in our render
    assert lit.mean() > 0.3
    ours_mean = ours["Combined"][..., :3].mean(axis=-1)[lit].mean()
    theirs_mean = theirs[lit].mean()
    assert theirs_mean > 0.01
    assert abs(ours_mean / theirs_mean - 1.0) < 0.10, (ours_mean, theirs_mean)


def _penumbra_width(scene, angle, tmp_path):
    scene.objects["Sun"].data.angle = angle
    shadow = render_passes(scene, tmp_path / f"penumbra_{angle}.exr")["Shadow"][..., 0]
    partial = (shadow > 0.05) & (shadow < 0.95)
    return partial.sum()


def test_a_larger_light_angle_widens_the_penumbra(tmp_path):
    root = node(
        "union",
        node("plane"),
        node("transform", node("box", half_size=(0.6, 0.6, 0.6)), location=(0.0, 0.0, 1.6)),
    )
    scene = new_scene(root, size=SIZE, camera_location=(0, -6, 6), camera_rotation=(0.8, 0, 0))
    scene.objects["Sun"].rotation_euler = (0.4, 0.0, 0.3)
    scene.view_layers[0].sdf.use_pass_shadow = True
    narrow = _penumbra_width(scene, 0.02, tmp_path)
    wide = _penumbra_width(scene, 0.25, tmp_path)
    scene.sdf.soft_shadows = False
    hard = _penumbra_width(scene, 0.25, tmp_path)
    assert wide > 2 * narrow > 0
    assert hard < narrow  # soft shadows off: only the pixels the edge crosses


def test_what_lies_behind_an_area_light_casts_no_shadow(tmp_path):
    # Direct: an area light 2 cm under a ceiling lights the floor as it does with no ceiling
    # (a shadow ray passing the ceiling on its way to the light counted it as an occluder:
    # a Cornell box rendered nearly black)
    floor = node("material", node("plane"), base_color=(0.8, 0.8, 0.8), roughness=1.0)
    ceiling = node("transform", node("box", half_size=(3.0, 3.0, 0.05)), location=(0, 0, 2.05))
    lit = {}
    for name, root in (("open", floor), ("ceiling", node("union", floor, ceiling))):
        scene = new_scene(root, size=(48, 27), camera_location=(0.0, -4.0, 1.0))
        scene.camera.rotation_euler = (1.2, 0.0, 0.0)
        bpy.data.objects.remove(scene.objects["Sun"])
        set_world_color(scene, (0.0, 0.0, 0.0))
        light = bpy.data.objects.new("Area", bpy.data.lights.new("Area", 'AREA'))
        light.data.energy, light.data.size = 60.0, 0.5
        light.location = (0.0, 0.0, 1.98)
        scene.collection.objects.link(light)
        scene.view_layers[0].use_pass_z = True
        passes = render_passes(scene, tmp_path / f"{name}.exr")
        on_floor = passes["Depth"][..., 0] < 1e9
        lit[name] = float(passes["Combined"][..., :3][on_floor].mean())
    assert lit["open"] > 0.05
    assert lit["ceiling"] == pytest.approx(lit["open"], rel=0.03)


def _isolated_dark(shadow, where):
    """Pixels of `where` at least 0.5 darker than the median of their eight neighbours."""
    pad = np.pad(shadow, 1, mode="edge")
    h, w = shadow.shape
    around = [
        pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
        if dy or dx
    ]
    return int(((shadow < np.median(around, axis=0) - 0.5) & where).sum())


def _mandelbulb_scene(height, size, camera, sun, angle):
    """A Mandelbulb on a plane under one sun, AO off, with the Shadow and Material Index passes
    (the bulb's index is 1). `camera`: (location, rotation); `sun`: its rotation."""
    bulb = node(
        "material",
        node("transform", node("mandelbulb"), location=(0.0, 0.0, height)),
        base_color=(0.85, 0.5, 0.3),
    )
    scene = new_scene(
        node("union", node("plane"), bulb),
        size=size,
        camera_location=camera[0],
        camera_rotation=camera[1],
    )
    scene.objects["Sun"].rotation_euler = sun
    scene.objects["Sun"].data.angle = angle
    scene.sdf.ao_strength = 0.0
    layer = scene.view_layers[0]
    layer.sdf.use_pass_shadow = True
    layer.use_pass_material_index = True
    return scene


@pytest.mark.parametrize("accelerate", [False, True])
def test_a_fractal_darkens_the_soft_shadow_only_where_it_casts_one(accelerate, tmp_path):
    # A Mandelbulb's distance estimate is no bound: between two steps it can grow by more than
    # the step. The triangulated penumbra read that as a closest approach of zero, so soft
    # shadow rays passing near the bulb went black: without acceleration a floor lit by a sun
    # behind the camera rendered in shadow everywhere, and with it the bulb was speckled.
    behind_the_camera = (0.5, 0.0, 0.0)  # and high
    camera = ((0.0, -7.0, 2.0), (1.35, 0.0, 0.0))
    scene = _mandelbulb_scene(1.2, (160, 90), camera, behind_the_camera, 0.1)
    scene.sdf.accelerate = accelerate
    passes = render_passes(scene, tmp_path / "bulb.exr")
    shadow = passes["Shadow"][..., 0]
    on_bulb = passes["Material Index"][..., 0] > 0.5
    assert 0.1 < on_bulb.mean() < 0.5
    front_floor = shadow[:15]  # between the camera and the bulb (rows bottom-up)
    assert not on_bulb[:15].any()
    assert front_floor.min() > 0.99, front_floor.min()


def test_soft_shadows_speckle_a_fractal_no_more_than_hard_shadows(tmp_path):
    # Issue 17's S3 speckle: lit ridges of a Mandelbulb were dotted with dark pixels under a
    # soft sun, three times as many as under a hard one (the penumbra read a growing
    # distance estimate as a touch). What dots remain are the fractal's own sub-pixel shadows,
    # which a hard shadow shows alike.
    camera = ((0.0, -3.4, 2.0), (1.34, 0.0, 0.0))  # S3_mandelbulb's framing
    scene = _mandelbulb_scene(1.3, (240, 135), camera, (0.7, 0.3, -0.4), 0.08)
    dots = {}
    for soft in (True, False):
        scene.sdf.soft_shadows = soft
        passes = render_passes(scene, tmp_path / f"soft_{soft}.exr")
        on_bulb = passes["Material Index"][..., 0] > 0.5
        assert on_bulb.mean() > 0.5
        dots[soft] = _isolated_dark(passes["Shadow"][..., 0], on_bulb)
    assert dots[False] > 0  # the measure sees the fractal's own dots
    assert dots[True] < 1.25 * dots[False], dots


def test_the_specular_highlight_stays_finite_where_view_and_light_meet():
    """sdf_specular where the view and the light directions coincide (the sun behind the
    camera: v.h rounds above 1, and pow of a negative base is NaN) or oppose (v + l = 0).
    Found as two NaN pixels of bench/scale.py's eight spheres, on the floor."""
    probe = (
        "vec3 v = normalize(vec3(pixel - 16.0, 7.0));"
        "float same = sdf_specular(vec3(0.0, 0.0, 1.0), v, v, 0.4, vec3(0.04)).r;"
        "vec3 n = normalize(v + vec3(0.0, 0.0, 9.0));"
        "float opposed = sdf_specular(n, v, -v, 0.4, vec3(0.04)).r;"
        "out_color = vec4(same, opposed, 0.0, 1.0);"
    )
    values = glsl_probe(probe, (32, 32))[0]
    assert np.isfinite(values).all(), f"{np.isnan(values[..., :2]).sum(axis=(0, 1))} NaN"
    assert (values[..., 0] > 0.0).all()  # the highlight's peak: it is there
