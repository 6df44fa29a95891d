"""The add-on registers into Blender the way an artist meets it."""

import bpy
from spheretracer.node_tree.nodes import node_idname
from spheretracer.sdf_engine import registry
from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID
from spheretracer.sdf_engine.registry import Kind


def _engines():
    """Engine ids the scene accepts now (the static RNA enum does not list add-on engines)."""
    render = bpy.context.scene.render
    previous, accepted = render.engine, []
    for engine in (ENGINE_ID, 'CYCLES'):
        try:
            render.engine = engine
            accepted.append(engine)
        except TypeError:
            pass
    render.engine = previous
    return accepted


def _can_make_nodes():
    try:
        tree = bpy.data.node_groups.new("Probe", "SDFNodeTree")
    except TypeError:
        return False
    try:
        tree.nodes.new("SDFNodeSphere")
        return True
    except RuntimeError:
        return False
    finally:
        bpy.data.node_groups.remove(tree)


def test_register_unregister_register_again_in_one_process(addon):
    addon.unregister()
    try:
        assert not hasattr(bpy.types.Scene, "sdf")
        assert ENGINE_ID not in _engines()
        assert not _can_make_nodes()
    finally:
        addon.register()
    assert hasattr(bpy.types.Scene, "sdf") and ENGINE_ID in _engines()
    addon.unregister()
    addon.register()
    assert ENGINE_ID in _engines() and _can_make_nodes()


def test_the_engine_is_offered_in_the_render_engine_list():
    from spheretracer.sdf_engine.blender.render_engine import SDFRenderEngine

    assert ENGINE_ID in _engines()
    assert SDFRenderEngine.bl_label == "Spheretracer"


def test_the_node_editor_offers_the_tree_type_and_a_node_per_op():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    tree = bpy.data.node_groups.new("T", "SDFNodeTree")
    for op in registry.all_ops():
        node = tree.nodes.new(node_idname(op.id))
        if op.kind is Kind.INPUT:  # values on the node, offered as outputs
            assert [s.identifier for s in node.outputs] == [name for name, _ in op.outputs]
            assert all(hasattr(node, p.name) for p in op.params)
            continue
        # menus, the object whose points or mesh a node uses and a Blender material sit on
        # the node
        kept = (registry.POINTS, registry.GRID, registry.SURFACE)
        on_node = [p for p in op.params if p.items or p.type in kept]
        assert all(hasattr(node, p.name) for p in on_node)
        sockets = [p.name for p in op.params if p not in on_node]
        assert [s.identifier for s in node.inputs] == list(op.inputs) + sockets
        assert node.outputs[0].identifier == "shape"
    assert tree.nodes.new("SDFNodeOutput").inputs[0].bl_idname == "SDFSocketShape"


def test_stock_render_panels_show_for_the_engine():
    for panel in (
        "RENDER_PT_format",
        "RENDER_PT_output",
        "RENDER_PT_color_management",
        "RENDER_PT_frame_range",
        "DATA_PT_light",
        "DATA_PT_lens",
        "RENDER_PT_stereoscopy",  # Output Properties > Views
        "DATA_PT_camera_stereoscopy",
    ):
        assert ENGINE_ID in getattr(bpy.types, panel).COMPAT_ENGINES, panel
    for panel in ("SDF_PT_render_scene", "SDF_PT_render_tracing", "SDF_PT_render_light_paths"):
        assert getattr(bpy.types, panel).is_registered
    assert bpy.types.SDF_PT_camera_panorama.is_registered


def test_the_panorama_panel_offers_each_types_own_settings():
    from spheretracer.sdf_engine.blender.ui import _PANORAMA_ROWS
    from spheretracer.sdf_engine.camera import PANORAMA_TYPES

    camera = bpy.data.cameras.new("Panoramic")
    kinds = {item.identifier for item in camera.bl_rna.properties["panorama_type"].enum_items}
    assert kinds == set(PANORAMA_TYPES)  # every type Blender has is rendered
    for rows in _PANORAMA_ROWS.values():
        for block in rows:
            for prop, _ in block:
                assert prop in camera.bl_rna.properties, prop


def test_the_new_scene_tree_operator_makes_a_tree_with_an_output():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.sdf.scene_tree_new() == {'FINISHED'}
    tree = bpy.context.scene.sdf.node_tree
    assert tree.bl_idname == "SDFNodeTree"
    assert [n.bl_idname for n in tree.nodes] == ["SDFNodeOutput"]
