"""Builds a node tree from scene IR: the add-on's API for making scenes in code (the demo,
tests, pipelines). The inverse of to_ir.convert, with a tidy left-to-right layout."""

from __future__ import annotations

import bpy
import numpy as np

from ..sdf_engine import ir, trampoline
from ..sdf_engine.registry import COLOR, GRID, IDENTITY, MATRIX, POINTS, SURFACE
from . import shader_tree
from .ids import TREE_IDNAME
from .nodes import SDFNodeOutput, node_idname
from .version_update import DATA_VERSION

COLUMN, ROW = 260.0, 220.0


def build_tree(name: str, root: ir.Node):
    """A new SDFNodeTree named `name` whose Scene Output is fed by `root`."""
    tree = bpy.data.node_groups.new(name, TREE_IDNAME)
    tree.sdf_data_version = DATA_VERSION
    output = tree.nodes.new(SDFNodeOutput.bl_idname)
    output.location = (0.0, 0.0)
    made: dict[int, bpy.types.Node] = {}
    rows = [0]

    def make(n: ir.Node, depth: int):  # a generator for trampoline.run: trees may be deep
        if id(n) in made:
            return made[id(n)]
        node = tree.nodes.new(node_idname(n.op))
        made[id(n)] = node
        op = n.definition
        for param in op.params:
            value = n.params[param.name]
            if param.items:
                setattr(node, param.name, param.items[value][0])
                continue
            if param.type is POINTS:  # read from an object: one holding these points
                setattr(node, param.name, _points_object(f"{op.label} Points", value))
                continue
            if param.type is GRID:  # a mesh grid comes from a mesh object the caller sets
                continue
            if param.type is SURFACE:  # the graph's Blender material, or one made of it
                if value is not None:
                    setattr(node, param.name, _material_of(value))
                continue
            if param.type is MATRIX:  # matrices come from Object Info nodes, not from sockets
                if tuple(value) != IDENTITY:
                    raise ValueError(f"{op.label}: link an Object Info node to set a matrix")
                continue
            node.inputs[param.name].default_value = (*value, 1.0) if param.type is COLOR else value
        # a variadic op's one socket takes every child, in order
        names = op.inputs * len(n.inputs) if op.variadic else op.inputs
        for name, child in zip(names, n.inputs, strict=False):
            made_child = yield (child, depth + 1)
            tree.links.new(made_child.outputs["shape"], node.inputs[name])
        if not n.inputs:
            rows[0] += 1
        node.location = (-COLUMN * depth, -ROW * rows[0])
        return node

    tree.links.new(trampoline.run(make, root, 1).outputs["shape"], output.inputs["shape"])
    return tree


def _material_of(graph):
    """The Blender material the graph was read from, where it still reads so; else a new one
    built of the graph."""
    found = bpy.data.materials.get(graph.name) if graph.name else None
    if found is not None:
        again = shader_tree.read(found, lambda _: None, graph.generated)
        if again.key == graph.key and _same_values(again.values(), graph.values()):
            return found
    return shader_tree.build(graph)


def _same_values(a: dict, b: dict) -> bool:
    """Within Blender's float32 storage."""
    return a.keys() == b.keys() and all(np.allclose(a[k], b[k], rtol=1e-6, atol=1e-7) for k in a)


def _points_object(name: str, points):
    """A mesh object in the current scene whose vertices are these points (Instance on
    Points reads them back). Only moved points can be vertices: rotated or scaled ones need
    an instancer the caller makes."""
    linear = points.matrices[:, :3, :3]
    if not np.allclose(linear, np.eye(3)):
        raise ValueError(f"{name}: only points that are moved, not rotated or scaled, build")
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(m[:3, 3]) for m in points.matrices], [], [])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj
