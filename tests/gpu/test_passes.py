"""Render passes and anti-aliasing: every pass with Blender's channel layout, first-hit passes
from the pixel centre (never averaged), and the material index from the material algebra."""

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine import reference
from spheretracer.sdf_engine.blender import extract
from spheretracer.sdf_engine.blender.properties import settings_of
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes

VIEW = {"camera_location": (0.0, -6.0, 1.0), "camera_rotation": (1.45, 0.0, 0.0)}
RED = {"base_color": (0.9, 0.1, 0.1)}
BLUE = {"base_color": (0.1, 0.1, 0.9), "emission": (0.2, 0.6, 1.0), "emission_strength": 2.0}
CHANNELS = {
    "Combined": 4,
    "Depth": 1,
    "Normal": 3,
    "Material Index": 1,
    "Position": 3,
    "Ambient Occlusion": 3,
    "Emission": 3,
    "Shadow": 1,
    "Steps": 1,
}


def _two_bodies(combine):
    red = node(
        "material", node("transform", node("sphere", radius=0.8), location=(-0.5, 0, 0)), **RED
    )
    blue = node(
        "material",
        node("transform", node("box", half_size=(0.5, 0.5, 0.5)), location=(0.6, 0, 0.2)),
        **BLUE,
    )
    return node(combine, red, blue, **({"k": 0.5} if combine == "smooth_union" else {}))


def _all_passes(scene):
    layer = scene.view_layers[0]
    for flag in (
        "use_pass_z",
        "use_pass_normal",
        "use_pass_material_index",
        "use_pass_position",
        "use_pass_ambient_occlusion",
        "use_pass_emit",
    ):
        setattr(layer, flag, True)
    layer.sdf.use_pass_shadow = layer.sdf.use_pass_steps = True


def test_every_pass_is_written_with_blenders_channel_layout(tmp_path):
    scene = new_scene(node("union", _two_bodies("union"), node("plane", offset=-1.0)), **VIEW)
    _all_passes(scene)
    passes = render_passes(scene, tmp_path / "all.exr")
    assert {name: p.shape[-1] for name, p in passes.items()} == CHANNELS
    hit = passes["Depth"][..., 0] < 1e9
    normals = passes["Normal"][hit]
    assert np.allclose(np.linalg.norm(normals, axis=-1), 1.0, atol=1e-3)
    # Position is the hit point: its distance from the camera along the view axis is the depth.
    camera = np.array(VIEW["camera_location"])
    forward = np.array([0.0, np.sin(1.45), -np.cos(1.45)])
    planar = (passes["Position"][hit] - camera) @ forward
    assert np.allclose(planar, passes["Depth"][..., 0][hit], rtol=1e-3)
    assert passes["Emission"][..., 2].max() == pytest.approx(2.0, rel=1e-3)  # the blue body glows
    assert (
        passes["Ambient Occlusion"][hit].min() < 0.8 < passes["Ambient Occlusion"][hit].max() <= 1.0
    )  # creases darken
    assert passes["Shadow"][hit].min() < 0.5 < passes["Shadow"][hit].max()
    assert passes["Steps"].max() > passes["Steps"].min() >= 1


@pytest.mark.parametrize("combine", ["union", "smooth_union"])
def test_the_material_index_pass_matches_the_numpy_material_algebra(combine, tmp_path):
    root = _two_bodies(combine)
    scene = new_scene(root, size=(64, 36), **VIEW)
    scene.view_layers[0].use_pass_material_index = True
    scene.view_layers[0].use_pass_z = True
    passes = render_passes(scene, tmp_path / "index.exr")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    expected = reference.trace(
        root, extract.camera_of(depsgraph), extract.film_of(scene), settings_of(scene)
    )
    both = expected.hit & (passes["Depth"][..., 0] < 1e9)
    index = passes["Material Index"][..., 0][both]
    assert set(np.unique(expected.material[both])) == {1, 2}  # both bodies are seen
    assert (index == expected.material[both]).mean() >= 0.99


def test_anti_aliasing_blends_edges_and_leaves_depth_unaveraged(tmp_path):
    root = node("transform", node("box", half_size=(0.8, 0.8, 0.8)), rotation=(0.3, 0.5, 0.7))
    scene = new_scene(root, size=(64, 36), **VIEW)
    scene.render.film_transparent = True
    scene.view_layers[0].use_pass_z = True
    single = render_passes(scene, tmp_path / "one.exr")
    scene.sdf.samples = 16
    many = render_passes(scene, tmp_path / "many.exr")
    alpha_one, alpha_many = single["Combined"][..., 3], many["Combined"][..., 3]
    assert set(np.unique(alpha_one)) <= {0.0, 1.0}  # one sample: every pixel in or out
    edge = (alpha_many > 0.05) & (alpha_many < 0.95)
    assert edge.sum() > 20  # edges now cover pixels partly
    assert np.array_equal(single["Depth"], many["Depth"])  # depth from the centre ray only
