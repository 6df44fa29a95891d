"""Blender materials on bodies, node by node against Blender itself.

Each case is a small Shader Editor tree whose value feeds an Emission shader. Cycles bakes it
(Bake type Emit) on a 2 x 2 plane, and a second bake gives the very points it shaded (their
Position through an Emission): the engine's numpy twin evaluates the material there and must
agree within 1e-3. The engine's GPU program then evaluates the same material (the field probe
over the plane's pixel centres, the base colour of a Diffuse BSDF fed by the value) and must
equal its numpy twin there. So the chain Blender = numpy = GPU holds for every node type."""

from __future__ import annotations

import numpy as np
import pytest
from spheretracer.node_tree.build import build_tree
from spheretracer.node_tree.to_ir import convert
from spheretracer.sdf_engine import evaluate, ir
from spheretracer.sdf_engine.blender.ids import ENGINE_ID
from support import every_shader_node, new_scene, probe_field, render_passes, save_failure

SIZE = 24  # pixels a side of the baked plane
# A unit box's bounds: Generated coordinates over [-1, 1]^3, as Blender's for a 2 x 2 plane
# (its flat Z maps to one half).
BODY = ir.node("box", half_size=(1.0, 1.0, 1.0))
# Cases that read where they are shaded: a slab whose top face lies 0.05 above the probe's
# points, so the field's normal there is +Z, as the baked plane's.
SHADED = ("fresnel", "layer_weight", "geometry_normal", "reflection", "image_box")
PLANE = ir.node("transform", ir.node("box", half_size=(2.0, 2.0, 0.5)), location=(0, 0, -0.45))


# The cases: (name, build(tree) -> the output socket to check) --------------------------------
def _in(node, identifier):
    """A socket by identifier: the Mix node's sockets share their names across its types."""
    return next(s for s in node.inputs if s.identifier == identifier)


def _out(node, identifier):
    return next(s for s in node.outputs if s.identifier == identifier)


def _object_xy(t, sx=2.3, ox=0.17, sy=1.7, oy=-0.31):
    """Two numbers varying over the plane, x across and y up, offset so that they are rarely
    equal (where a discontinuous operation would then hang on the bake's rounding)."""
    coords = t.nodes.new("ShaderNodeTexCoord")
    split = t.nodes.new("ShaderNodeSeparateXYZ")
    t.links.new(coords.outputs["Object"], split.inputs[0])
    out = []
    for axis, scale, offset in ((0, sx, ox), (1, sy, oy)):
        m = t.nodes.new("ShaderNodeMath")
        m.operation = 'MULTIPLY_ADD'
        t.links.new(split.outputs[axis], m.inputs[0])
        m.inputs[1].default_value, m.inputs[2].default_value = scale, offset
        out.append(m.outputs[0])
    return out


def _biased(t, socket, bias=8.0):
    """socket + bias: Emission bakes keep positive values only."""
    m = t.nodes.new("ShaderNodeMath")
    m.operation = 'ADD'
    t.links.new(socket, m.inputs[0])
    m.inputs[1].default_value = bias
    return m.outputs[0]


def _math(operation, use_clamp=False, ranges=None, bias=8.0):
    """`ranges`: (scale x, offset x, scale y, offset y) of the two inputs where the default's
    would blow up (a division by nearly zero), so that the comparison measures the operation
    and not the float rounding of where Cycles shades."""

    def build(t):
        a, b = _object_xy(t, *(ranges or ()))
        m = t.nodes.new("ShaderNodeMath")
        m.operation, m.use_clamp = operation, use_clamp
        t.links.new(a, m.inputs[0])
        t.links.new(b, m.inputs[1])
        m.inputs[2].default_value = 0.35
        return _biased(t, m.outputs[0], bias)

    return build


# Inputs for the operations that blow up near some value: b away from 0 (a division), from 1
# (a logarithm's base) and from the minimum (a wrap's range); a within (-pi/2, pi/2) (tangent).
MATH_INPUTS = {
    'DIVIDE': {"ranges": (2.3, 0.17, 0.8, 1.2)},
    'LOGARITHM': {"ranges": (2.0, 2.1, 0.75, 2.25)},
    'WRAP': {"ranges": (2.3, 0.17, 0.75, 2.25)},
    'TANGENT': {"ranges": (1.3, 0.0, 1.7, -0.31)},
    'DEGREES': {"bias": 150.0},
}


def _generated_colour(t):
    coords = t.nodes.new("ShaderNodeTexCoord")
    return coords.outputs["Generated"]


def _mix_colour(blend, clamp_result=False):
    def build(t):
        mix = t.nodes.new("ShaderNodeMix")
        mix.data_type, mix.blend_type, mix.clamp_result = 'RGBA', blend, clamp_result
        t.links.new(_generated_colour(t), _in(mix, "A_Color"))
        _in(mix, "B_Color").default_value = (0.3, 0.8, 0.55, 1.0)
        _, y = _object_xy(t, sy=0.5, oy=0.5)
        t.links.new(y, _in(mix, "Factor_Float"))
        return _biased_colour(t, _out(mix, "Result_Color"))

    return build


def _biased_colour(t, socket):
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = 'RGBA', 'ADD'
    _in(mix, "Factor_Float").default_value = 1.0
    t.links.new(socket, _in(mix, "A_Color"))
    _in(mix, "B_Color").default_value = (8.0, 8.0, 8.0, 1.0)
    return _out(mix, "Result_Color")


def _gradient(kind):
    def build(t):
        g = t.nodes.new("ShaderNodeTexGradient")
        g.gradient_type = kind
        if kind in ('SPHERICAL', 'QUADRATIC_SPHERE', 'RADIAL', 'DIAGONAL'):  # about the centre
            coords = t.nodes.new("ShaderNodeTexCoord")
            t.links.new(coords.outputs["Object"], g.inputs["Vector"])
        return g.outputs["Color"]

    return build


def _checker(t):
    c = t.nodes.new("ShaderNodeTexChecker")
    c.inputs["Scale"].default_value = 3.0
    c.inputs["Color1"].default_value = (0.9, 0.4, 0.1, 1.0)
    return c.outputs["Color"]


def _checker_object(t):
    c = t.nodes.new("ShaderNodeTexChecker")
    coords = t.nodes.new("ShaderNodeTexCoord")
    t.links.new(coords.outputs["Object"], c.inputs["Vector"])
    c.inputs["Scale"].default_value = 2.5
    return c.outputs["Fac"]


def _map_range(interpolation, clamp=True):
    def build(t):
        a, _ = _object_xy(t)
        m = t.nodes.new("ShaderNodeMapRange")
        m.interpolation_type, m.clamp = interpolation, clamp
        t.links.new(a, m.inputs["Value"])
        for name, v in (("From Min", -1.0), ("From Max", 1.5), ("To Min", 0.2), ("To Max", 2.0)):
            m.inputs[name].default_value = v
        return _biased(t, m.outputs["Result"])

    return build


def _map_range_vector(interpolation, clamp=True):
    def build(t):
        a, _ = _object_vectors(t)
        m = t.nodes.new("ShaderNodeMapRange")
        m.data_type, m.interpolation_type, m.clamp = 'FLOAT_VECTOR', interpolation, clamp
        t.links.new(a, _in(m, "Vector"))
        for name, v in (
            ("From_Min_FLOAT3", (-1.0, 1.2, -0.5)),  # (y's range reversed)
            ("From_Max_FLOAT3", (1.5, -0.8, 1.0)),
            ("To_Min_FLOAT3", (0.2, 0.1, 1.0)),
            ("To_Max_FLOAT3", (2.0, 0.9, 0.3)),
            ("Steps_FLOAT3", (3.0, 5.0, 2.0)),
        ):
            _in(m, name).default_value = v
        return _biased_colour(t, _out(m, "Vector"))

    return build


def _clamp(kind):
    def build(t):
        a, b = _object_xy(t)
        c = t.nodes.new("ShaderNodeClamp")
        c.clamp_type = kind
        t.links.new(a, c.inputs["Value"])
        t.links.new(b, c.inputs["Min"])
        c.inputs["Max"].default_value = 0.4
        return _biased(t, c.outputs["Result"])

    return build


def _colour_node(bl_idname, **inputs):
    def build(t):
        n = t.nodes.new(bl_idname)
        t.links.new(_generated_colour(t), n.inputs["Color"])
        for name, value in inputs.items():
            if isinstance(value, str):  # a link from the varying number
                a, _ = _object_xy(t, sx=0.6, ox=0.7)
                t.links.new(a, n.inputs[name])
            else:
                n.inputs[name].default_value = value
        return _biased_colour(t, n.outputs[0])

    return build


def _mix_float(t):
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type = 'FLOAT'
    a, b = _object_xy(t)
    t.links.new(a, _in(mix, "A_Float"))
    t.links.new(b, _in(mix, "B_Float"))
    _, y = _object_xy(t, sy=0.7, oy=0.3)
    t.links.new(y, _in(mix, "Factor_Float"))
    return _biased(t, _out(mix, "Result_Float"))


def _mix_vector(t):
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type, mix.factor_mode = 'VECTOR', 'NON_UNIFORM'
    t.links.new(_generated_colour(t), _in(mix, "A_Vector"))
    _in(mix, "B_Vector").default_value = (0.9, -0.2, 0.4)
    coords = t.nodes.new("ShaderNodeTexCoord")
    t.links.new(coords.outputs["Object"], _in(mix, "Factor_Vector"))
    return _biased_colour(t, _out(mix, "Result_Vector"))


def _separate_combine(t):
    split = t.nodes.new("ShaderNodeSeparateColor")
    t.links.new(_generated_colour(t), split.inputs["Color"])
    join = t.nodes.new("ShaderNodeCombineXYZ")
    t.links.new(split.outputs["Blue"], join.inputs["X"])
    t.links.new(split.outputs["Red"], join.inputs["Y"])
    join.inputs["Z"].default_value = 0.25
    again = t.nodes.new("ShaderNodeCombineColor")
    xyz = t.nodes.new("ShaderNodeSeparateXYZ")
    t.links.new(join.outputs[0], xyz.inputs[0])
    t.links.new(xyz.outputs["Y"], again.inputs["Red"])
    t.links.new(xyz.outputs["X"], again.inputs["Green"])
    t.links.new(xyz.outputs["Z"], again.inputs["Blue"])
    return again.outputs[0]


def _colour_modes(separate, combine):
    def build(t):
        split = t.nodes.new("ShaderNodeSeparateColor")
        split.mode = separate
        t.links.new(_generated_colour(t), split.inputs["Color"])
        join = t.nodes.new("ShaderNodeCombineColor")
        join.mode = combine
        for a, b in (("Red", "Red"), ("Green", "Green"), ("Blue", "Blue")):
            t.links.new(split.outputs[a], join.inputs[b])
        return join.outputs[0]

    return build


def _values(t):
    value, rgb = t.nodes.new("ShaderNodeValue"), t.nodes.new("ShaderNodeRGB")
    value.outputs[0].default_value = 0.37
    rgb.outputs[0].default_value = (0.1, 0.6, 0.9, 1.0)
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type = 'RGBA'
    t.links.new(value.outputs[0], _in(mix, "Factor_Float"))
    t.links.new(rgb.outputs[0], _in(mix, "A_Color"))
    t.links.new(_generated_colour(t), _in(mix, "B_Color"))
    return _out(mix, "Result_Color")


def _position(t):
    geometry = t.nodes.new("ShaderNodeNewGeometry")
    return _biased_colour(t, geometry.outputs["Position"])


def _colour_to_number(t):
    """A colour into a number socket: Blender's luminance."""
    m = t.nodes.new("ShaderNodeMath")
    m.operation = 'MULTIPLY'
    t.links.new(_generated_colour(t), m.inputs[0])
    m.inputs[1].default_value = 2.0
    return m.outputs[0]


def _noise(
    kind,
    normalize=True,
    distortion=0.0,
    detail=2.5,
    output="Fac",
    roughness=0.55,
    dimensions='3D',
):
    def build(t):
        n = t.nodes.new("ShaderNodeTexNoise")
        n.noise_dimensions, n.noise_type, n.normalize = dimensions, kind, normalize
        if dimensions in ('1D', '4D'):  # W varying over the plane too
            x, _ = _object_xy(t, 1.3, 0.4)
            t.links.new(x, _in(n, "W"))
        if dimensions != '1D':
            t.links.new(t.nodes.new("ShaderNodeTexCoord").outputs["Object"], n.inputs["Vector"])
        values = {"Scale": 2.5, "Detail": detail, "Roughness": roughness}
        values.update({"Distortion": distortion, "Offset": 0.3, "Gain": 1.2})
        for name, value in values.items():
            _in(n, name).default_value = value  # (by identifier: some are hidden by type)
        return _biased_colour(t, n.outputs[output])

    return build


def _ramp(
    interpolation,
    stops=((0.1, (0.9, 0.2, 0.1, 1.0)), (0.45, (0.1, 0.8, 0.3, 0.5)), (0.8, (0.2, 0.3, 1.0, 0.0))),
    output="Color",
    source="x",
):
    """A Color Ramp of `stops` over a number rising across the plane (or a Noise)."""

    def build(t):
        ramp = t.nodes.new("ShaderNodeValToRGB")
        band = ramp.color_ramp
        band.interpolation = interpolation
        while len(band.elements) > len(stops):
            band.elements.remove(band.elements[-1])
        while len(band.elements) < len(stops):
            band.elements.new(0.5)
        for element, (position, colour) in zip(band.elements, stops, strict=True):
            element.position, element.color = position, colour
        if source == "noise":
            noise = t.nodes.new("ShaderNodeTexNoise")
            noise.inputs["Scale"].default_value = 3.0
            t.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
        else:
            a, _ = _object_xy(t, sx=0.55, ox=0.45)
            t.links.new(a, ramp.inputs["Fac"])
        return ramp.outputs[output]

    return build


def _object_vectors(t, scale=1.3):
    """Two vectors varying over the plane: the Object coordinate scaled and one turned."""
    coords = t.nodes.new("ShaderNodeTexCoord")
    a = t.nodes.new("ShaderNodeVectorMath")
    a.operation = 'MULTIPLY_ADD'
    t.links.new(coords.outputs["Object"], a.inputs[0])
    a.inputs[1].default_value = (scale, 0.9 * scale, 1.0)
    a.inputs[2].default_value = (0.21, -0.33, 0.57)
    b = t.nodes.new("ShaderNodeVectorMath")  # away from zero on each axis (a divisor)
    b.operation = 'MULTIPLY_ADD'
    t.links.new(a.outputs[0], b.inputs[0])
    b.inputs[1].default_value = (0.3, -0.25, 0.35)
    b.inputs[2].default_value = (1.2, 1.5, 1.1)
    return a.outputs[0], b.outputs[0]


def _vector_math(operation, output="Vector"):
    def build(t):
        # (within (-pi/2, pi/2) for the tangent: its poles blow up float rounding)
        a, b = _object_vectors(t, scale=0.7 if operation == 'TANGENT' else 1.3)
        m = t.nodes.new("ShaderNodeVectorMath")
        m.operation = operation
        t.links.new(a, m.inputs[0])
        t.links.new(b, m.inputs[1])
        m.inputs[2].default_value = (0.4, -0.2, 0.9)
        _in(m, "Scale").default_value = 0.7
        out = m.outputs["Value" if operation in ('DOT_PRODUCT', 'DISTANCE', 'LENGTH') else "Vector"]
        return _biased_colour(t, out)

    return build


def _mapping(kind):
    def build(t):
        a, _ = _object_vectors(t)
        m = t.nodes.new("ShaderNodeMapping")
        m.vector_type = kind
        t.links.new(a, _in(m, "Vector"))
        _in(m, "Location").default_value = (0.3, -0.2, 0.1)
        _in(m, "Rotation").default_value = (0.4, -0.7, 1.1)
        _in(m, "Scale").default_value = (1.5, 0.6, 0.8)
        return _biased_colour(t, m.outputs[0])

    return build


def _rotate(kind, invert=False):
    def build(t):
        a, _ = _object_vectors(t)
        m = t.nodes.new("ShaderNodeVectorRotate")
        m.rotation_type, m.invert = kind, invert
        t.links.new(a, _in(m, "Vector"))
        _in(m, "Center").default_value = (0.2, 0.1, -0.3)
        _in(m, "Axis").default_value = (0.3, -0.4, 0.8)
        _in(m, "Angle").default_value = 0.9
        _in(m, "Rotation").default_value = (0.4, -0.7, 1.1)
        return _biased_colour(t, m.outputs[0])

    return build


def _white_noise(dimensions):
    def build(t):
        """White noise of whole coordinates: a hash of float bits, so its input is snapped (the
        points where Cycles shades are known to float precision only)."""
        a, _ = _object_vectors(t, scale=3.0)
        snap = t.nodes.new("ShaderNodeVectorMath")
        snap.operation = 'FLOOR'
        t.links.new(a, snap.inputs[0])
        n = t.nodes.new("ShaderNodeTexWhiteNoise")
        n.noise_dimensions = dimensions
        t.links.new(snap.outputs[0], _in(n, "Vector"))
        axes = t.nodes.new("ShaderNodeSeparateXYZ")  # W: the snapped point's X
        t.links.new(snap.outputs[0], axes.inputs[0])
        t.links.new(axes.outputs["X"], _in(n, "W"))
        return n.outputs["Color"]

    return build


def _wave(kind, direction, profile, distortion=0.0):
    def build(t):
        w = t.nodes.new("ShaderNodeTexWave")
        w.wave_type, w.wave_profile = kind, profile
        if kind == 'BANDS':
            w.bands_direction = direction
        else:
            w.rings_direction = direction
        _in(w, "Scale").default_value = 0.7
        _in(w, "Distortion").default_value = distortion
        _in(w, "Phase Offset").default_value = 0.4
        return w.outputs["Color"]

    return build


def _magic(depth, distortion):
    def build(t):
        m = t.nodes.new("ShaderNodeTexMagic")
        m.turbulence_depth = depth
        coords = t.nodes.new("ShaderNodeTexCoord")
        t.links.new(coords.outputs["Object"], m.inputs["Vector"])
        _in(m, "Scale").default_value = 1.7
        _in(m, "Distortion").default_value = distortion
        return _biased_colour(t, m.outputs["Color"])  # (undistorted, it leaves [0, 1])

    return build


def _voronoi(feature, metric='EUCLIDEAN', output="Distance", normalize=False, **values):
    def build(t):
        m = t.nodes.new("ShaderNodeTexVoronoi")
        m.feature, m.distance, m.normalize = feature, metric, normalize
        coords = t.nodes.new("ShaderNodeTexCoord")
        t.links.new(coords.outputs["Object"], m.inputs["Vector"])
        _in(m, "Scale").default_value = 2.3
        for name, value in values.items():
            _in(m, name.title()).default_value = value
        out = m.outputs[output]
        return _biased_colour(t, out) if output == "Position" else out

    return build


def _brick(output="Color", offset=0.5, squash=1.0, frequencies=(2, 2), **values):
    def build(t):
        b = t.nodes.new("ShaderNodeTexBrick")
        b.offset, b.squash = offset, squash
        b.offset_frequency, b.squash_frequency = frequencies
        coords = t.nodes.new("ShaderNodeTexCoord")
        t.links.new(coords.outputs["Object"], b.inputs["Vector"])
        _in(b, "Scale").default_value = 1.9
        _in(b, "Color1").default_value = (0.9, 0.3, 0.1, 1.0)
        _in(b, "Mortar").default_value = (0.2, 0.4, 0.6, 1.0)
        for name, value in values.items():
            _in(b, name.replace("_", " ").title()).default_value = value
        return b.outputs[output]

    return build


def _unit_vectors(t):
    """A unit vector varying over the plane, facing +Z (a normal to link)."""
    a, _ = _object_vectors(t, scale=0.6)
    up = t.nodes.new("ShaderNodeVectorMath")
    up.operation = 'MULTIPLY_ADD'
    t.links.new(a, up.inputs[0])
    up.inputs[1].default_value = (1.0, 1.0, 0.0)
    up.inputs[2].default_value = (0.0, 0.0, 1.0)
    unit = t.nodes.new("ShaderNodeVectorMath")
    unit.operation = 'NORMALIZE'
    t.links.new(up.outputs[0], unit.inputs[0])
    return unit.outputs[0]


def _fresnel(linked_normal):
    def build(t):
        f = t.nodes.new("ShaderNodeFresnel")
        if linked_normal:
            t.links.new(_unit_vectors(t), f.inputs["Normal"])
            f.inputs["IOR"].default_value = 1.45
        else:  # (seen along the normal: the IOR varies instead)
            x, _ = _object_xy(t)
            ior = t.nodes.new("ShaderNodeMath")
            ior.operation = 'MULTIPLY_ADD'
            t.links.new(x, ior.inputs[0])
            ior.inputs[1].default_value, ior.inputs[2].default_value = 0.8, 1.9
            t.links.new(ior.outputs[0], f.inputs["IOR"])
        return f.outputs[0]

    return build


def _layer_weight(output, blend):
    def build(t):
        w = t.nodes.new("ShaderNodeLayerWeight")
        t.links.new(_unit_vectors(t), w.inputs["Normal"])
        w.inputs["Blend"].default_value = blend
        return w.outputs[output]

    return build


def _shading_vector(node, output):
    def build(t):
        n = t.nodes.new(node)
        a, _ = _object_vectors(t, scale=0.3)
        add = t.nodes.new("ShaderNodeVectorMath")
        add.operation = 'ADD'
        t.links.new(n.outputs[output], add.inputs[0])
        t.links.new(a, add.inputs[1])
        return _biased_colour(t, add.outputs[0])

    return build


# Image files as OpenImageIO writes them: (extension, pixel type); Blender reads the 16-bit
# PNG and the EXR as float images.
FILES = {"png8": (".png", "uint8"), "png16": (".png", "uint16"), "exr": (".exr", "half")}


def _file_image(kind, size):
    import tempfile

    import bpy
    import OpenImageIO as oiio

    suffix, pixel_type = FILES[kind]
    width, height = size
    rng = np.random.default_rng(11)
    pixels = rng.uniform(0.0, 1.0, (height, width, 3)).astype(np.float32)
    path = f"{tempfile.mkdtemp(prefix='sdf-image-')}/texels_{kind}{suffix}"
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(width, height, 3, pixel_type))
    out.write_image(pixels)
    out.close()
    return bpy.data.images.load(path)


def _test_image(kind="byte", size=(7, 5), alpha=False):
    """A small image of seeded random texels: 8-bit sRGB ("byte"), 8-bit in another colour
    space ("noncolor", "acescg") or float ("float", HDR values above 1)."""
    import bpy

    name = f"texels {kind} {size} {alpha}"
    if name in bpy.data.images:
        return bpy.data.images[name]
    width, height = size
    if kind in FILES:
        return _file_image(kind, size)
    image = bpy.data.images.new(name, width, height, alpha=True, float_buffer=kind == "float")
    # (the colour space first: setting it regenerates a generated image's pixels)
    if kind == "noncolor":
        image.colorspace_settings.name = "Non-Color"
    elif kind == "acescg":
        image.colorspace_settings.name = "ACEScg"
    rng = np.random.default_rng(7)
    pixels = rng.uniform(0.0, 2.5 if kind == "float" else 1.0, (height, width, 4))
    pixels[..., 3] = rng.uniform(0.2, 1.0, (height, width)) if alpha else 1.0
    image.pixels.foreach_set(pixels.astype(np.float32).ravel())
    image.alpha_mode = 'STRAIGHT' if alpha else 'NONE'
    image.pack()  # (Cycles reads it as a file would be)
    return image


def _image(
    interpolation='Linear',
    extension='REPEAT',
    projection='FLAT',
    kind="byte",
    blend=0.0,
    vector="scaled",
    output="Color",
    alpha=False,
):
    """Image Texture of _test_image at coordinates that run past its edges ("scaled"), inside
    it ("inside"), or its implicit UV ("uv")."""

    def build(t):
        n = t.nodes.new("ShaderNodeTexImage")
        n.image = _test_image(kind, alpha=alpha)
        n.interpolation, n.extension, n.projection = interpolation, extension, projection
        n.projection_blend = blend
        if vector != "uv":
            spans = (1.15, 0.3, 1.3, 0.4) if vector == "scaled" else (0.45, 0.5, 0.42, 0.5)
            a, b = _object_xy(t, *spans)
            xyz = t.nodes.new("ShaderNodeCombineXYZ")
            t.links.new(a, xyz.inputs[0])
            t.links.new(b, xyz.inputs[1])
            xyz.inputs[2].default_value = 0.35
            t.links.new(xyz.outputs[0], n.inputs["Vector"])
        if output == "both":  # Color + Alpha: the colour as Cycles gives it with Alpha used
            mix = t.nodes.new("ShaderNodeMix")
            mix.data_type, mix.blend_type = 'RGBA', 'ADD'
            _in(mix, "Factor_Float").default_value = 1.0
            t.links.new(n.outputs["Color"], _in(mix, "A_Color"))
            t.links.new(n.outputs["Alpha"], _in(mix, "B_Color"))
            return _out(mix, "Result_Color")
        socket = n.outputs[output]
        return _biased_colour(t, socket) if kind == "acescg" else socket

    return build


def _curves(kind, extend='EXTRAPOLATED', fac=1.0):
    """RGB Curves of the Generated colour, or Float Curve of a number that runs past the
    curve's range ([-0.2, 1.2] against [0, 1]), with points moved and added."""

    def build(t):
        n = t.nodes.new("ShaderNodeRGBCurve" if kind == "rgb" else "ShaderNodeFloatCurve")
        mapping = n.mapping
        mapping.extend = extend
        if kind == "rgb":
            combined, red = mapping.curves[3], mapping.curves[0]
            combined.points.new(0.4, 0.6)
            red.points[0].location = (0.1, 0.2)
            red.points.new(0.7, 0.3)
            mapping.curves[2].points[1].location = (0.9, 0.7)
            t.links.new(_generated_colour(t), n.inputs["Color"])
        else:
            curve = mapping.curves[0]
            curve.points[0].location = (0.0, 0.3)
            curve.points.new(0.35, 0.8).handle_type = 'VECTOR'
            curve.points.new(0.7, 0.2)
            x, _ = _object_xy(t, 0.7, 0.5)
            t.links.new(x, n.inputs["Value"])
        mapping.update()
        (n.inputs["Fac"] if kind == "rgb" else n.inputs["Factor"]).default_value = fac
        out = n.outputs[0]
        return _biased(t, out) if kind == "float" else out

    return build


def _hue_saturation(t):
    n = t.nodes.new("ShaderNodeHueSaturation")
    t.links.new(_generated_colour(t), _in(n, "Color"))
    _in(n, "Hue").default_value = 0.3
    _in(n, "Saturation").default_value = 1.4
    _in(n, "Value").default_value = 0.8
    _in(n, "Fac").default_value = 0.9
    return n.outputs[0]


MATH = [
    'ADD', 'SUBTRACT', 'MULTIPLY', 'DIVIDE', 'MULTIPLY_ADD', 'POWER', 'LOGARITHM', 'SQRT',
    'INVERSE_SQRT', 'ABSOLUTE', 'EXPONENT', 'MINIMUM', 'MAXIMUM', 'LESS_THAN', 'GREATER_THAN',
    'SIGN', 'COMPARE', 'SMOOTH_MIN', 'SMOOTH_MAX', 'ROUND', 'FLOOR', 'CEIL', 'TRUNC', 'FRACT',
    'MODULO', 'FLOORED_MODULO', 'WRAP', 'SNAP', 'PINGPONG', 'SINE', 'COSINE', 'TANGENT',
    'ARCSINE', 'ARCCOSINE', 'ARCTANGENT', 'ARCTAN2', 'SINH', 'COSH', 'TANH', 'RADIANS',
    'DEGREES',
]  # fmt: skip
VECTOR_MATH = [
    'ADD', 'SUBTRACT', 'MULTIPLY', 'DIVIDE', 'MULTIPLY_ADD', 'CROSS_PRODUCT', 'PROJECT',
    'REFLECT', 'REFRACT', 'FACEFORWARD', 'DOT_PRODUCT', 'DISTANCE', 'LENGTH', 'SCALE',
    'NORMALIZE', 'ABSOLUTE', 'POWER', 'SIGN', 'MINIMUM', 'MAXIMUM', 'FLOOR', 'CEIL', 'FRACTION',
    'MODULO', 'WRAP', 'SNAP', 'SINE', 'COSINE', 'TANGENT',
]  # fmt: skip
BLENDS = [
    'MIX', 'DARKEN', 'MULTIPLY', 'BURN', 'LIGHTEN', 'SCREEN', 'DODGE', 'ADD', 'OVERLAY',
    'SOFT_LIGHT', 'LINEAR_LIGHT', 'DIFFERENCE', 'EXCLUSION', 'SUBTRACT', 'DIVIDE', 'HUE',
    'SATURATION', 'COLOR', 'VALUE',
]  # fmt: skip
CASES = {
    **{f"math_{op.lower()}": _math(op, **MATH_INPUTS.get(op, {})) for op in MATH},
    "math_clamped": _math('SUBTRACT', use_clamp=True),
    **{f"mix_{b.lower()}": _mix_colour(b) for b in BLENDS},
    "mix_clamped_result": _mix_colour('LINEAR_LIGHT', clamp_result=True),
    "mix_float": _mix_float,
    "mix_vector_per_axis": _mix_vector,
    **{
        f"gradient_{k.lower()}": _gradient(k)
        for k in (
            'LINEAR',
            'QUADRATIC',
            'EASING',
            'DIAGONAL',
            'SPHERICAL',
            'QUADRATIC_SPHERE',
            'RADIAL',
        )
    },  # fmt: skip
    **{
        f"noise_{k.lower()}": _noise(k)
        for k in (
            'FBM',
            'MULTIFRACTAL',
            'RIDGED_MULTIFRACTAL',
            'HYBRID_MULTIFRACTAL',
            'HETERO_TERRAIN',
        )
    },  # fmt: skip
    "noise_fbm_not_normalized": _noise('FBM', normalize=False, detail=3.0),
    "noise_distorted_colour": _noise('FBM', distortion=0.7, output="Color"),
    "noise_whole_detail_colour": _noise('FBM', detail=0.0, output="Color"),
    **{
        f"noise_{d.lower()}_{k.lower()}": _noise(k, dimensions=d, distortion=0.4, output="Color")
        for d in ('1D', '2D', '4D')
        for k in ('FBM', 'RIDGED_MULTIFRACTAL')
    },
    "noise_4d_plain": _noise('FBM', dimensions='4D', detail=0.0),
    "noise_4d_plain_colour": _noise('FBM', dimensions='4D', detail=0.0, output="Color"),
    **{f"ramp_{k.lower()}": _ramp(k) for k in ('LINEAR', 'EASE', 'CONSTANT')},
    "ramp_alpha": _ramp('LINEAR', output="Alpha"),
    "ramp_one_stop": _ramp('LINEAR', stops=((0.3, (0.2, 0.6, 0.9, 1.0)),)),
    "ramp_of_noise": _ramp('LINEAR', source="noise"),
    **{f"vector_math_{op.lower()}": _vector_math(op) for op in VECTOR_MATH},
    **{f"mapping_{k.lower()}": _mapping(k) for k in ('POINT', 'TEXTURE', 'VECTOR', 'NORMAL')},
    **{
        f"rotate_{k.lower()}": _rotate(k)
        for k in ('AXIS_ANGLE', 'X_AXIS', 'Y_AXIS', 'Z_AXIS', 'EULER_XYZ')
    },  # fmt: skip
    "rotate_inverted": _rotate('EULER_XYZ', invert=True),
    "rotate_axis_inverted": _rotate('AXIS_ANGLE', invert=True),
    **{f"white_noise_{d.lower()}": _white_noise(d) for d in ('1D', '2D', '3D', '4D')},
    "wave_bands_x_sine": _wave('BANDS', 'X', 'SIN'),
    "wave_bands_diagonal_saw": _wave('BANDS', 'DIAGONAL', 'SAW'),
    "wave_rings_spherical_triangle": _wave('RINGS', 'SPHERICAL', 'TRI'),
    "wave_rings_z_distorted": _wave('RINGS', 'Z', 'SIN', distortion=2.0),
    "voronoi_f1": _voronoi('F1'),
    "voronoi_f1_lattice": _voronoi('F1', randomness=0.0),  # (no hash)
    "voronoi_f1_colour": _voronoi('F1', output="Color"),
    "voronoi_f1_position": _voronoi('F1', output="Position"),
    "voronoi_f2_manhattan": _voronoi('F2', 'MANHATTAN'),
    "voronoi_f2_colour": _voronoi('F2', 'CHEBYCHEV', output="Color"),
    "voronoi_f1_minkowski": _voronoi('F1', 'MINKOWSKI', exponent=0.7, randomness=0.8),
    "voronoi_smooth_f1": _voronoi('SMOOTH_F1', smoothness=0.6),
    "voronoi_smooth_f1_colour": _voronoi('SMOOTH_F1', output="Color", smoothness=0.6),
    "voronoi_f1_normalized": _voronoi('F1', 'CHEBYCHEV', normalize=True, randomness=0.7),
    "voronoi_f2_normalized": _voronoi('F2', normalize=True),
    "voronoi_edge": _voronoi('DISTANCE_TO_EDGE'),
    "voronoi_edge_normalized": _voronoi('DISTANCE_TO_EDGE', normalize=True, randomness=0.6),
    "voronoi_radius": _voronoi('N_SPHERE_RADIUS', output="Radius"),
    "brick": _brick(),
    "brick_mortar": _brick("Fac", mortar_size=0.1, mortar_smooth=0.4),
    "brick_hard_mortar": _brick("Fac", mortar_size=0.05, mortar_smooth=0.0),
    "brick_squashed": _brick(offset=0.3, squash=0.6, frequencies=(3, 2), bias=0.2),
    "brick_narrow": _brick(brick_width=0.3, row_height=0.4, bias=-0.3, frequencies=(1, 4)),
    "fresnel_normal": _fresnel(True),
    "fresnel_ior": _fresnel(False),
    "layer_weight_fresnel": _layer_weight("Fresnel", 0.3),
    "layer_weight_facing": _layer_weight("Facing", 0.7),
    "layer_weight_facing_low": _layer_weight("Facing", 0.2),
    "geometry_normal": _shading_vector("ShaderNodeNewGeometry", "Normal"),
    "geometry_normal_incoming": _shading_vector("ShaderNodeNewGeometry", "Incoming"),
    "reflection": _shading_vector("ShaderNodeTexCoord", "Reflection"),
    "magic_depth_0": _magic(0, 1.0),
    "magic_depth_2": _magic(2, 2.0),
    "magic_depth_10": _magic(10, 1.5),
    "magic_undistorted": _magic(0, 0.0),
    "hue_saturation": _hue_saturation,
    "texcoord_camera": _shading_vector("ShaderNodeTexCoord", "Camera"),
    "texcoord_window": _shading_vector("ShaderNodeTexCoord", "Window"),
    "rgb_curves": _curves("rgb"),
    "rgb_curves_half": _curves("rgb", fac=0.6),
    "float_curve": _curves("float"),
    "float_curve_horizontal": _curves("float", extend='HORIZONTAL'),
    **{
        f"image_{i.lower()}_{e.lower()}": _image(i, e)
        for i in ('Linear', 'Closest', 'Cubic', 'Smart')
        for e in ('REPEAT', 'EXTEND', 'CLIP', 'MIRROR')
    },
    "image_uv": _image(vector="uv"),
    "image_float": _image('Linear', kind="float"),
    **{f"image_file_{kind}": _image('Linear', kind=kind) for kind in FILES},
    "image_non_color": _image('Cubic', kind="noncolor"),
    "image_acescg": _image('Closest', kind="acescg"),
    "image_straight_alpha": _image('Linear', kind="byte", alpha=True),
    "image_straight_alpha_alpha": _image('Cubic', kind="byte", alpha=True, output="Alpha"),
    "image_straight_alpha_both": _image('Linear', kind="byte", alpha=True, output="both"),
    "image_sphere": _image('Linear', projection='SPHERE', vector="inside"),
    "image_tube": _image('Linear', projection='TUBE', vector="inside"),
    "image_box_top": _image('Linear', projection='BOX', blend=0.2),
    "checker_generated": _checker,
    "checker_object": _checker_object,
    **{
        f"map_range_{k.lower()}": _map_range(k)
        for k in ('LINEAR', 'STEPPED', 'SMOOTHSTEP', 'SMOOTHERSTEP')
    },  # fmt: skip
    "map_range_unclamped": _map_range('LINEAR', clamp=False),
    "clamp_minmax": _clamp('MINMAX'),
    "clamp_range": _clamp('RANGE'),
    "invert": _colour_node("ShaderNodeInvert", Fac="linked"),
    "rgb_to_bw": _colour_node("ShaderNodeRGBToBW"),
    "gamma": _colour_node("ShaderNodeGamma", Gamma="linked"),
    "bright_contrast": _colour_node("ShaderNodeBrightContrast", Bright=0.1, Contrast="linked"),
    "separate_combine": _separate_combine,
    **{
        f"map_range_vector_{k.lower()}": _map_range_vector(k)
        for k in ('LINEAR', 'STEPPED', 'SMOOTHSTEP', 'SMOOTHERSTEP')
    },
    "map_range_vector_unclamped": _map_range_vector('LINEAR', clamp=False),
    **{
        f"colour_{a.lower()}_{b.lower()}": _colour_modes(a, b)
        for a, b in (('HSV', 'RGB'), ('HSL', 'RGB'), ('RGB', 'HSV'), ('RGB', 'HSL'), ('HSL', 'HSL'))
    },
    "value_rgb": _values,
    "geometry_position": _position,
    "colour_to_number": _colour_to_number,
}


# Blender's side --------------------------------------------------------------------------------
def _new_material(name):
    """A material with nodes (5.0's always have them; 4.5's are switched on)."""
    import bpy

    material = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0):
        material.use_nodes = True
    return material


def _materials(name, build):
    """The case as Cycles bakes it (its value into an Emission) and as the engine probes it
    (its value as a Diffuse BSDF's colour, the base colour the probe reads)."""

    baked = _new_material(name)
    t = baked.node_tree
    t.nodes.clear()
    output = t.nodes.new("ShaderNodeOutputMaterial")
    value = build(t)
    emission = t.nodes.new("ShaderNodeEmission")
    t.links.new(value, emission.inputs["Color"])
    t.links.new(emission.outputs[0], output.inputs["Surface"])
    probed = baked.copy()
    probed.name = f"{name} probed"
    t = probed.node_tree
    emission = next(n for n in t.nodes if n.bl_idname == "ShaderNodeEmission")
    diffuse = t.nodes.new("ShaderNodeBsdfDiffuse")
    t.links.new(emission.inputs["Color"].links[0].from_socket, diffuse.inputs["Color"])
    output = next(n for n in t.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    t.links.new(diffuse.outputs[0], output.inputs["Surface"])
    t.nodes.remove(emission)
    return baked, probed


def _bake(scene, material, rotation=None) -> np.ndarray:
    """Cycles' Emit bake of `material` on a 2 x 2 plane at the origin (its vertices turned by
    `rotation`, a 3 x 3 matrix, the object itself not): (SIZE, SIZE, 3), rows bottom-up as the
    probe's."""
    import bpy

    scene.render.engine = 'CYCLES'
    scene.cycles.device, scene.cycles.samples = 'CPU', 1
    mesh = bpy.data.meshes.new("Plane")
    corners = np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], dtype=float)
    if rotation is not None:
        corners = corners @ np.asarray(rotation).T
    mesh.from_pydata([tuple(c) for c in corners], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new()
    for loop, corner in zip(uv.data, ((0, 0), (1, 0), (1, 1), (0, 1)), strict=False):
        loop.uv = corner
    plane = bpy.data.objects.new("Plane", mesh)
    scene.collection.objects.link(plane)
    mesh.materials.append(material)
    image = bpy.data.images.new("Bake", SIZE, SIZE, float_buffer=True)
    target = material.node_tree.nodes.new("ShaderNodeTexImage")
    target.image = image
    material.node_tree.nodes.active = target
    bpy.context.view_layer.objects.active = plane
    plane.select_set(True)
    bpy.ops.object.bake(type='EMIT', margin=0)
    pixels = np.array(image.pixels[:], dtype=np.float64).reshape(SIZE, SIZE, 4)[..., :3]
    bpy.data.objects.remove(plane)
    bpy.data.images.remove(image)
    material.node_tree.nodes.remove(target)
    scene.render.engine = ENGINE_ID
    return pixels


def _points_material(bias=4.0):
    """Bakes where Cycles shades: its Position, biased positive for the Emit bake."""

    m = _new_material("Points")
    t = m.node_tree
    t.nodes.clear()
    geometry, add = t.nodes.new("ShaderNodeNewGeometry"), t.nodes.new("ShaderNodeVectorMath")
    add.operation = 'ADD'
    add.inputs[1].default_value = (bias,) * 3
    emission, output = t.nodes.new("ShaderNodeEmission"), t.nodes.new("ShaderNodeOutputMaterial")
    t.links.new(geometry.outputs["Position"], add.inputs[0])
    t.links.new(add.outputs[0], emission.inputs["Color"])
    t.links.new(emission.outputs[0], output.inputs["Surface"])
    return m, bias


# The engine's side -----------------------------------------------------------------------------
def _engine_scene(scene, material, body=BODY):
    tree = build_tree("Case", ir.node("material", body))
    next(n for n in tree.nodes if n.bl_idname == "SDFNodeMaterial").blender_material = material
    scene.sdf.node_tree = tree
    settings = scene.sdf
    settings.debug_mode = 'FIELD'
    settings.probe_slices = 1
    settings.probe_min, settings.probe_max = (-1.0, -1.0, -1e-4), (1.0, 1.0, 1e-4)
    scene.view_layers[0].use_pass_position = True  # the probe's base colour
    return tree


def _camera_context(scene):
    import bpy
    from spheretracer.sdf_engine.blender import extract
    from spheretracer.sdf_engine.blender.properties import settings_of
    from spheretracer.sdf_engine.frame import frame_context

    depsgraph = bpy.context.evaluated_depsgraph_get()
    return frame_context(extract.camera_of(depsgraph), extract.film_of(scene), settings_of(scene))


def _centres() -> np.ndarray:
    """The probe's points: the plane's pixel centres, rows bottom-up."""
    c = -1.0 + 2.0 * (np.arange(SIZE) + 0.5) / SIZE
    x, y = np.meshgrid(c, c)
    return np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3)


@pytest.fixture(scope="module")
def cycles_points():
    """Where Cycles shades the plane's pixels (the same for every case)."""
    scene = new_scene(None, size=(SIZE, SIZE))
    material, bias = _points_material()
    return _bake(scene, material).reshape(-1, 3) - bias


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_node_gives_blenders_value_in_numpy_and_on_the_gpu(case, cycles_points, tmp_path):
    scene = new_scene(None, size=(SIZE, SIZE))
    baked, probed = _materials(case, CASES[case])
    blender = _bake(scene, baked).reshape(-1, 3)
    tree = _engine_scene(scene, probed, PLANE if case.startswith(SHADED) else BODY)
    conversion = convert(tree)
    assert not conversion.warnings, conversion.warnings  # every node of the case compiles
    root = conversion.root
    ctx = _camera_context(scene)  # (the scene camera: Texture Coordinate's Camera, Window)
    twin = evaluate.surface(root, cycles_points, ctx)["base_color"]
    gpu = render_passes(scene, tmp_path / "probe.exr")["Position"][..., :3].reshape(-1, 3)
    at_centres = evaluate.surface(root, _centres(), ctx)["base_color"]
    assert np.ptp(blender) > 1e-3 or case.startswith(
        ("math_sign", "math_compare")
    ), "the case varies over the plane"
    errors = {"blender-numpy": np.abs(blender - twin), "gpu-numpy": np.abs(gpu - at_centres)}
    # (an 8-bit image within 1/255, as the file holds it)
    # (a 16-bit PNG: Cycles' own sRGB decoding of 16-bit texels is 2.2e-3 off the exact one)
    eight_bit = case.startswith("image_") and not case.endswith(("float", "exr"))
    tolerance = 1 / 255 if eight_bit else 1e-3
    if errors["blender-numpy"].max() > tolerance or errors["gpu-numpy"].max() > 1e-4 * (
        1.0 + np.abs(at_centres).max()
    ):
        shape = (SIZE, SIZE, 3)
        images = {"blender": blender, "numpy": twin, "gpu": gpu, "numpy_centres": at_centres}
        folder = save_failure(
            f"blender_material_{case}", {k: v.reshape(shape) for k, v in images.items()}
        )
        worst = {k: float(v.max()) for k, v in errors.items()}
        pytest.fail(f"{case}: largest differences {worst}; images in {folder}")


# Planes facing each side of the box, and between sides (two blended, three near a corner).
BOX_FACINGS = {
    "+x": (0.0, 1.5707963, 0.0),
    "-x": (0.0, -1.5707963, 0.0),
    "+y": (-1.5707963, 0.0, 0.0),
    "-y": (1.5707963, 0.0, 0.0),
    "-z": (3.1415926, 0.0, 0.0),
    "edge": (-0.7, 0.0, 0.0),
    "corner": (-0.6, 0.65, 0.0),
    "near_corner": (-0.9, 0.5, 0.3),
}


@pytest.mark.parametrize("blend", [0.0, 0.3, 0.8])
@pytest.mark.parametrize("facing", sorted(BOX_FACINGS))
def test_box_projection_gives_cycles_sides_and_blends(facing, blend):
    """Box projection by the shading normal on planes facing every way: Cycles' bake against
    the numpy twin there (the GPU's equals the twin's on the +Z face: the node cases)."""
    from mathutils import Euler

    rotation = np.array(Euler(BOX_FACINGS[facing]).to_matrix())
    scene = new_scene(None, size=(SIZE, SIZE))
    points, bias = _points_material()
    where = _bake(scene, points, rotation).reshape(-1, 3) - bias
    baked, probed = _materials(
        f"box {facing} {blend}", _image('Linear', projection='BOX', blend=blend)
    )
    blender = _bake(scene, baked, rotation).reshape(-1, 3)
    slab = ir.node("box", half_size=(2.0, 2.0, 0.5))
    moved = ir.node(
        "transform",
        slab,
        location=tuple(rotation @ (0.0, 0.0, -0.45)),
        rotation=BOX_FACINGS[facing],
    )
    tree = _engine_scene(scene, probed, moved)
    twin = evaluate.surface(convert(tree).root, where)["base_color"]
    worst = float(np.abs(blender - twin).max())
    assert np.ptp(blender) > 1e-2
    assert worst < 1 / 255, f"{facing}, blend {blend}: largest difference {worst}"


@pytest.mark.parametrize("fold", [True, False], ids=["folded", "values read"])
def test_a_material_of_every_node_type_gives_numpys_colour_through_the_volume(fold, tmp_path):
    root = ir.node("material", ir.node("sphere", radius=0.6), blender_material=every_shader_node())
    field = probe_field(root, tmp_path, extent=1.0, fold=fold)
    gpu, twin = field["gpu"]["red"], field["numpy"]["red"]
    assert np.ptp(twin) > 0.1  # the colour varies over the volume
    worst = float(np.abs(gpu - twin).max())
    if worst > 1e-4 * (1.0 + np.abs(twin).max()):
        folder = save_failure(f"every_shader_node_{fold}", {"gpu": gpu, "numpy": twin})
        pytest.fail(f"largest difference {worst}; images in {folder}")


def test_read_gives_back_the_graph_build_made(tmp_path):
    from spheretracer.node_tree import shader_tree

    new_scene(None)
    graph = every_shader_node()
    notes = []
    again = shader_tree.read(shader_tree.build(graph), notes.append, graph.generated)
    assert not notes
    assert again.key == graph.key
    ours, theirs = again.values(), graph.values()
    assert ours.keys() == theirs.keys()
    for name in ours:  # (Blender keeps its values in float32)
        np.testing.assert_allclose(ours[name], theirs[name], rtol=1e-6, err_msg=name)


# On bodies in renders -------------------------------------------------------------------------
LOOK = {  # Principled values, and the same as the Material node's own
    "Base Color": ((0.7, 0.3, 0.1, 1.0), "base_color", (0.7, 0.3, 0.1)),
    "Metallic": (0.6, "metallic", 0.6),
    "Roughness": (0.25, "roughness", 0.25),
    "Specular IOR Level": (0.7, "specular", 0.7),
    "Emission Color": ((0.2, 0.4, 1.0, 1.0), "emission", (0.2, 0.4, 1.0)),
    "Emission Strength": (0.5, "emission_strength", 0.5),
}
SCENE = ir.node(
    "union",
    ir.node("sphere", radius=0.9),
    ir.node("plane", offset=-0.9),
)


def _principled(name="Look"):
    material = _new_material(name)
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    for socket, (value, _, _) in LOOK.items():
        bsdf.inputs[socket].default_value = value
    return material, bsdf


def _material_node(scene):
    return next(n for n in scene.sdf.node_tree.nodes if n.bl_idname == "SDFNodeMaterial")


@pytest.mark.parametrize("integrator", ['DIRECT', 'PATH'])
def test_a_principled_material_renders_as_the_material_node_with_its_values(integrator, tmp_path):
    own = {param: value for _, param, value in LOOK.values()}
    scene = new_scene(ir.node("material", SCENE, **own))
    scene.sdf.integrator = integrator
    scene.sdf.samples = 4 if integrator == 'PATH' else 1
    expected = render_passes(scene, tmp_path / "own.exr")["Combined"]
    material, _ = _principled()
    _material_node(scene).blender_material = material
    got = render_passes(scene, tmp_path / "blender.exr")["Combined"]
    assert expected[..., :3].mean() > 0.05  # a lit picture, not black
    assert np.abs(got - expected).max() < 1e-5


def test_a_glass_material_renders_as_the_material_node_all_transmission(tmp_path):
    """Glass BSDF is Principled's transmission: a sphere of it over a plane, refracting."""
    own = {"base_color": (0.6, 0.9, 0.7), "roughness": 0.15, "ior": 1.33, "transmission": 1.0}
    scene = new_scene(ir.node("material", SCENE, metallic=0.0, specular=0.5, **own))
    expected = render_passes(scene, tmp_path / "own.exr")["Combined"]
    material = _new_material("Glass")
    t = material.node_tree
    glass = t.nodes.new("ShaderNodeBsdfGlass")
    glass.inputs["Color"].default_value = (0.6, 0.9, 0.7, 1.0)
    glass.inputs["Roughness"].default_value = 0.15
    glass.inputs["IOR"].default_value = 1.33
    output = next(n for n in t.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    t.links.new(glass.outputs[0], output.inputs["Surface"])
    _material_node(scene).blender_material = material
    got = render_passes(scene, tmp_path / "blender.exr")["Combined"]
    assert expected[..., :3].mean() > 0.05  # a lit picture, not black
    assert np.abs(got - expected).max() < 1e-5


def test_geometry_gives_the_rendered_normal_and_the_direction_to_the_camera(tmp_path):
    """An Emission of Geometry's Normal (and then its Incoming), mapped to colours, equals
    the Normal pass (the direction from the Position pass to the camera) where rays hit."""
    scene = new_scene(ir.node("material", SCENE), size=(48, 32))
    scene.sdf.integrator, scene.sdf.samples = 'DIRECT', 1
    layer = scene.view_layers[0]
    layer.use_pass_normal = layer.use_pass_emit = layer.use_pass_position = True
    layer.use_pass_z = True
    material = _new_material("Facing")
    t = material.node_tree
    geometry, emission = t.nodes.new("ShaderNodeNewGeometry"), t.nodes.new("ShaderNodeEmission")
    mapped = t.nodes.new("ShaderNodeVectorMath")
    mapped.operation = 'MULTIPLY_ADD'
    mapped.inputs[1].default_value, mapped.inputs[2].default_value = (0.5,) * 3, (0.5,) * 3
    t.links.new(geometry.outputs["Normal"], mapped.inputs[0])
    t.links.new(mapped.outputs[0], emission.inputs["Color"])
    output = next(n for n in t.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    t.links.new(emission.outputs[0], output.inputs["Surface"])
    _material_node(scene).blender_material = material
    passes = render_passes(scene, tmp_path / "normal.exr")
    hit = passes["Depth"][..., 0] < 1e9
    assert 0.2 < hit.mean() < 1.0
    emitted = passes["Emission"][..., :3]
    np.testing.assert_allclose(emitted[hit], 0.5 * passes["Normal"][..., :3][hit] + 0.5, atol=1e-4)
    t.links.new(geometry.outputs["Incoming"], mapped.inputs[0])
    passes = render_passes(scene, tmp_path / "incoming.exr")
    to_camera = np.asarray(scene.camera.location) - passes["Position"][..., :3][hit]
    to_camera /= np.linalg.norm(to_camera, axis=-1, keepdims=True)
    np.testing.assert_allclose(passes["Emission"][..., :3][hit], 0.5 * to_camera + 0.5, atol=1e-3)


def test_an_unsupported_node_is_named_and_its_input_keeps_its_own_value(tmp_path):
    scene = new_scene(ir.node("material", SCENE))
    material, bsdf = _principled()
    plain = render_passes(scene, tmp_path / "default.exr")["Combined"]
    _material_node(scene).blender_material = material
    expected = render_passes(scene, tmp_path / "plain.exr")["Combined"]
    wires = material.node_tree.nodes.new("ShaderNodeWireframe")  # (bodies have no edges)
    wires.name = "Wires"
    material.node_tree.links.new(wires.outputs["Fac"], bsdf.inputs["Base Color"])
    warnings = convert(scene.sdf.node_tree).warnings
    assert any('"Wires"' in w and "not supported" in w and '"Base Color"' in w for w in warnings)
    from spheretracer.node_tree.nodes import NOTES

    assert any("Wires" in note for note in NOTES[(scene.sdf.node_tree.name, "Material")])
    got = render_passes(scene, tmp_path / "image.exr")["Combined"]
    assert np.abs(got - expected).max() < 1e-6, "Base Color kept its own value"
    assert np.abs(got - plain).max() > 0.05, "and the material's look is not the default's"


def test_inputs_the_integrators_do_not_model_are_named():
    new_scene(None)
    material, bsdf = _principled()
    bsdf.inputs["Coat Weight"].default_value = 0.5
    notes = []
    from spheretracer.node_tree import shader_tree

    shader_tree.read(material, notes.append)
    assert any("Coat Weight" in n and "not modelled" in n for n in notes)


def test_groups_reroutes_and_muted_nodes_read_as_blender_evaluates_them():
    import bpy
    from spheretracer.node_tree import shader_tree

    new_scene(None)
    material, bsdf = _principled()
    t = material.node_tree
    coords, scale = t.nodes.new("ShaderNodeTexCoord"), t.nodes.new("ShaderNodeMath")
    scale.operation = 'MULTIPLY'
    t.links.new(coords.outputs["Object"], scale.inputs[0])
    t.links.new(scale.outputs[0], bsdf.inputs["Roughness"])
    flat = shader_tree.read(material, lambda n: None)

    group = bpy.data.node_groups.new("Scale", "ShaderNodeTree")
    group.interface.new_socket("In", in_out='INPUT', socket_type='NodeSocketVector')
    group.interface.new_socket("Out", in_out='OUTPUT', socket_type='NodeSocketFloat')
    inside, g_in, g_out = (
        group.nodes.new(k) for k in ("ShaderNodeMath", "NodeGroupInput", "NodeGroupOutput")
    )
    inside.operation = 'MULTIPLY'
    group.links.new(g_in.outputs[0], inside.inputs[0])
    group.links.new(inside.outputs[0], g_out.inputs[0])
    node = t.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    reroute = t.nodes.new("NodeReroute")
    t.links.new(coords.outputs["Object"], node.inputs[0])
    t.links.new(node.outputs[0], reroute.inputs[0])
    t.links.new(reroute.outputs[0], bsdf.inputs["Roughness"])
    grouped = shader_tree.read(material, lambda n: None)
    assert grouped.key == flat.key and grouped.values() == flat.values()

    inside.mute = True  # a muted Math passes its first input on
    muted = shader_tree.read(material, lambda n: None)
    assert muted.key != flat.key and not any(n.type == "math" for n in muted.nodes)


def test_a_material_without_an_output_shows_its_viewport_colour_and_says_so():
    from spheretracer.node_tree import shader_tree

    new_scene(None)
    material = _new_material("Bare")
    material.node_tree.nodes.clear()
    material.diffuse_color = (0.1, 0.7, 0.2, 1.0)
    notes = []
    graph = shader_tree.read(material, notes.append)
    assert any("no Material Output" in n for n in notes)
    colour = graph.evaluate(np.zeros((1, 3)), np.zeros((1, 3)), *graph.values().values())
    assert colour["base_color"][0] == pytest.approx((0.1, 0.7, 0.2))


def test_a_value_edit_keeps_the_shader_and_a_relink_changes_it():
    scene = new_scene(ir.node("material", SCENE))
    material, bsdf = _principled()
    _material_node(scene).blender_material = material
    key = ir.topology_key(convert(scene.sdf.node_tree).root)
    bsdf.inputs["Roughness"].default_value = 0.9
    assert ir.topology_key(convert(scene.sdf.node_tree).root) == key
    value = material.node_tree.nodes.new("ShaderNodeValue")
    material.node_tree.links.new(value.outputs[0], bsdf.inputs["Roughness"])
    assert ir.topology_key(convert(scene.sdf.node_tree).root) != key


def test_the_same_material_on_many_bodies_compiles_one_function(tmp_path):
    from spheretracer.sdf_engine import codegen

    scene = new_scene(None)
    material, _ = _principled()
    bodies = [
        ir.node("transform", ir.node("material", ir.node("sphere", radius=0.3)), location=(x, 0, 0))
        for x in (-1, 0, 1)
    ]
    tree = build_tree("Many", ir.node("union", ir.node("union", *bodies[:2]), bodies[2]))
    for n in tree.nodes:
        if n.bl_idname == "SDFNodeMaterial":
            n.blender_material = material
    scene.sdf.node_tree = tree
    root = convert(tree).root
    functions = codegen.generate(root).functions
    assert functions.count("SdfMaterial sdfSurface_") == 1
    assert render_passes(scene, tmp_path / "many.exr")["Combined"][..., :3].max() > 0.1


@pytest.mark.parametrize("fold", [True, False], ids=["folded", "values read"])
def test_bodies_of_one_material_structure_share_one_call_and_read_their_own_values(fold, tmp_path):
    """Bodies of a union (no Join) whose Blender materials share a structure: one call of the
    graph's function in a loop, each body's values read from its own rows."""
    from spheretracer.sdf_engine import codegen
    from spheretracer.sdf_engine.shading import GNode, Graph, Link

    def look(i):
        nodes = (
            GNode("texture_coordinate", (0,)),
            GNode(
                "checker_texture",
                (),
                (None, (0.2 * i, 0.5, 0.3), (0.9, 0.1, 0.1), 5.0 + i),
                (Link(0, 3),),
            ),  # fmt: skip
            GNode("principled_bsdf", (), (), (Link(1),)),
        )
        return Graph(nodes, name=f"Look {i}")

    bodies = [
        ir.node(
            "transform",
            ir.node("material", ir.node("sphere", radius=0.35), blender_material=look(i)),
            location=(x, 0.0, 0.0),
        )
        for i, x in enumerate((-0.8, 0.0, 0.8))
    ]
    root = ir.node("union", ir.node("union", *bodies[:2]), bodies[2])
    scene = codegen.generate(root).scene
    assert scene.count("sdfSurface_") == 1, "one call site for the three bodies"
    field = probe_field(root, tmp_path, extent=1.3, fold=fold)
    gpu, twin = field["gpu"], field["numpy"]
    assert len(np.unique(twin["material"])) == 3  # the nearest body everywhere
    assert (gpu["material"] == twin["material"]).mean() >= 0.99
    assert np.ptp(twin["red"]) > 0.3
    assert (np.abs(gpu["red"] - twin["red"]) < 1e-3).mean() >= 0.99


@pytest.mark.parametrize("fold", [True, False], ids=["folded", "values read"])
def test_bodies_of_one_material_structure_in_a_join_read_their_own_values(fold, tmp_path):
    """A Join's group (joins.py) shares one body function among its instances, each reading
    its values from its rows: a Blender material's graph among them, with values of its own
    per body, next to bodies with the Material node's own values."""
    from spheretracer.sdf_engine.shading import GNode, Graph, Link

    def look(i):
        colour = (0.05 * i, 0.9 - 0.04 * i, 0.3)
        return Graph(
            (
                GNode("texture_coordinate", (0,)),
                GNode(
                    "checker_texture", (), (None, colour, (0.9, 0.2, 0.1), 6.0 + i), (Link(0, 3),)
                ),
                GNode("principled_bsdf", (), (), (Link(1),)),
            ),
            name=f"Ring {i}",
        )

    bodies = []
    for i in range(20):
        a = 2 * np.pi * i / 20
        shape = ir.node("sphere", radius=0.15)
        body = ir.node("material", shape, blender_material=look(i))
        bodies.append(ir.node("transform", body, location=(np.cos(a), np.sin(a), 0.0)))
    plain = ir.node("material", ir.node("box", half_size=(0.3, 0.3, 0.3)), base_color=(1, 0, 0))
    root = ir.node("union", ir.node("join", *bodies), plain)
    field = probe_field(root, tmp_path, extent=1.3, fold=fold)
    gpu, twin = field["gpu"], field["numpy"]
    assert len(np.unique(twin["material"])) >= 12  # the probe sees most of the bodies
    assert (gpu["material"] == twin["material"]).mean() >= 0.99
    assert (np.abs(gpu["red"] - twin["red"]) < 1e-3).mean() >= 0.99


def _glowing_image(image):
    """A material that shows its image as it is: Image Texture -> Emission."""
    material = _new_material(f"Shows {image.name if image else 'nothing'}")
    t = material.node_tree
    t.nodes.clear()
    texture, emission = t.nodes.new("ShaderNodeTexImage"), t.nodes.new("ShaderNodeEmission")
    texture.name, texture.image = "Photo", image
    t.links.new(texture.outputs["Color"], emission.inputs["Color"])
    t.links.new(emission.outputs[0], t.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    return material


@pytest.mark.parametrize("how", ["deleted file", "no image"])
def test_an_image_that_cannot_be_read_renders_magenta_and_says_why(how, tmp_path):
    import bpy
    import OpenImageIO as oiio

    scene = new_scene(ir.node("material", ir.node("sphere", radius=0.9)))
    image = None
    if how == "deleted file":
        path = tmp_path / "photo.png"
        oiio.ImageBuf(np.full((4, 4, 3), 0.5, np.float32)).write(str(path))
        image = bpy.data.images.load(str(path))
        path.unlink()
        image.reload()
    _material_node(scene).blender_material = _glowing_image(image)
    warnings = convert(scene.sdf.node_tree).warnings
    said = "no file" if image else "has no image"
    assert any('"Photo"' in w and said in w and "magenta" in w for w in warnings), warnings
    centre = render_passes(scene, tmp_path / "magenta.exr")["Combined"][18, 32, :3]
    assert centre[0] > 0.5 and centre[2] > 0.5 and centre[1] < 0.05 * centre[0], centre


def test_images_beyond_the_memory_limit_stop_the_render_with_what_they_need(tmp_path, monkeypatch):
    import bpy
    from spheretracer.node_tree.to_ir import TreeError
    from spheretracer.sdf_engine.shading.images import POOL

    scene = new_scene(ir.node("material", ir.node("sphere", radius=0.9)))
    large = bpy.data.images.new("Large", 1024, 512, float_buffer=True)
    _material_node(scene).blender_material = _glowing_image(large)
    monkeypatch.setattr(POOL, "limit_bytes", 4 * 2**20)
    with pytest.raises(
        TreeError, match=r"\"Large\" \(1024 x 512, 11 MiB\) does not fit in the 4 MiB"
    ):
        convert(scene.sdf.node_tree)
    with pytest.raises(RuntimeError, match="does not fit"):
        render_passes(scene, tmp_path / "large.exr")
    monkeypatch.undo()
    assert np.isfinite(render_passes(scene, tmp_path / "fits.exr")["Combined"]).all()


def test_footprint_filtering_brings_a_tiled_floor_near_its_supersampled_reference(tmp_path):
    """A tiled image on a floor seen to the horizon: at 1 sample, Filter Textures' mip levels
    come >= 3 dB nearer to 32 samples of plain texel reads than 1 sample of them does."""
    import bpy

    scene = new_scene(
        ir.node("material", ir.node("plane", offset=0.0)),
        size=(96, 54),
        camera_location=(0.0, -4.0, 0.6),
        camera_rotation=(1.52, 0.0, 0.0),
    )
    scene.sdf.adaptive_threshold = 0.0
    grid = bpy.data.images.new("Grid", 256, 256)
    grid.generated_type = 'COLOR_GRID'
    material = _new_material("Tiles")
    t = material.node_tree
    bsdf = next(n for n in t.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    texture, mapping = t.nodes.new("ShaderNodeTexImage"), t.nodes.new("ShaderNodeMapping")
    texture.image = grid
    mapping.inputs["Scale"].default_value = (2.0, 2.0, 2.0)
    t.links.new(t.nodes.new("ShaderNodeTexCoord").outputs["Object"], mapping.inputs[0])
    t.links.new(mapping.outputs[0], texture.inputs["Vector"])
    t.links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])
    _material_node(scene).blender_material = material

    def shot(name, samples, filtered):
        scene.sdf.samples, scene.sdf.texture_filter = samples, filtered
        image = render_passes(scene, tmp_path / f"{name}.exr")["Combined"][..., :3]
        return np.clip(image, 0.0, 1.0)

    reference = shot("reference", 32, False)
    errors = {
        name: float(np.mean((shot(name, 1, filtered) - reference) ** 2))
        for name, filtered in (("filtered", True), ("plain", False))
    }
    gain = 10.0 * np.log10(errors["plain"] / errors["filtered"])
    assert np.ptp(reference) > 0.3  # (a textured floor, not a blank)
    assert gain >= 3.0, f"{gain:.1f} dB nearer ({errors})"
