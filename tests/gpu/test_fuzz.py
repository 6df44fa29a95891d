"""Fuzzing: random node trees of every node type, with random links (invalid ones too) and
random values (NaN, infinities, negative sizes, huge counts). Each tree converts, or fails with
a clear error on the node that caused it; every accepted tree's parameter block is finite and
its generated GLSL compiles. Random valid trees evaluate the same in GLSL and numpy."""

import math

import bpy
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from spheretracer.node_tree.nodes import node_idname
from spheretracer.node_tree.to_ir import TreeError, convert
from spheretracer.sdf_engine import codegen, ir, registry
from spheretracer.sdf_engine.blender import gpu_runtime
from spheretracer.sdf_engine.registry import Kind, SceneContext
from support import probe_field, run_in_gpu_context, save_failure

NODE_TYPES = [node_idname(op.id) for op in registry.all_ops()] + [
    "SDFNodeOutput",
    "NodeReroute",
    "SDFNodeGroup",
]
SHAPE_TYPES = [node_idname(op.id) for op in registry.all_ops() if op.kind is not Kind.INPUT]
WEIRD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.sampled_from([0.0, -1.0, 1e30, -1e30, 1e-30, math.nan, math.inf, -math.inf]),
)
TREES = 2000  # per CI run; about a minute on two cores


@st.composite
def tree_specs(draw):
    """A tree as plain data (so hypothesis can shrink it): node types, socket values, links."""
    count = draw(st.integers(1, 7))
    types = [draw(st.sampled_from(NODE_TYPES)) for _ in range(count)]
    if draw(st.booleans()):  # end on a shape node, so a chain can reach the output
        types[-1] = draw(st.sampled_from(SHAPE_TYPES))
    values = draw(
        st.lists(
            st.tuples(
                st.integers(0, 6), st.integers(0, 12), WEIRD, st.integers(-(2**31), 2**31 - 1)
            ),
            max_size=8,
        )
    )
    links = draw(st.lists(st.tuples(*[st.integers(0, 12)] * 4), max_size=10))
    output = draw(st.tuples(st.integers(0, 6), st.integers(0, 3)))
    if draw(st.integers(0, 9)) == 0:
        output = None  # now and then no Scene Output at all
    chain = draw(st.booleans())  # feed each node into the next: deeper trees, more accepted
    return types, values, links, output, chain


def _build(tree, spec):
    types, values, links, output, chain = spec
    tree.nodes.clear()
    nodes = [tree.nodes.new(t) for t in types]
    for n, s, value, integer in values:
        sockets = [x for x in nodes[n % len(nodes)].inputs if hasattr(x, "default_value")]
        if sockets:
            socket = sockets[s % len(sockets)]
            current = socket.default_value
            if isinstance(current, bool):
                socket.default_value = bool(integer & 1)
            elif isinstance(current, int):
                socket.default_value = integer
            elif isinstance(current, float):
                socket.default_value = value
            else:
                socket.default_value = [value] * len(current)
    if chain:
        for source, target in zip(nodes, nodes[1:], strict=False):
            if not source.outputs:
                continue
            kind = source.outputs[0].bl_idname
            free = [x for x in target.inputs if not x.is_linked and x.bl_idname == kind]
            free = free or [x for x in target.inputs if not x.is_linked]
            if free:
                tree.links.new(source.outputs[0], free[0])
    for a, oa, b, ib in links:
        source, target = nodes[a % len(nodes)], nodes[b % len(nodes)]
        if source.outputs and target.inputs:
            tree.links.new(
                source.outputs[oa % len(source.outputs)], target.inputs[ib % len(target.inputs)]
            )
    if output is not None:
        scene_output = tree.nodes.new("SDFNodeOutput")
        source = nodes[-1] if chain else nodes[output[0] % len(nodes)]
        if source.outputs:
            tree.links.new(source.outputs[output[1] % len(source.outputs)], scene_output.inputs[0])


SHAPES = [o for o in registry.all_ops() if o.kind is not Kind.INPUT]
LEAVES = [o for o in SHAPES if not o.inputs]


@st.composite
def valid_trees(draw, depth=3):
    """Random IR trees with every op, values drawn inside each parameter's test range."""
    from support import param_range

    candidates = SHAPES if depth > 0 else LEAVES
    op = draw(st.sampled_from(candidates))
    params = {}
    for p in op.params:
        lo, hi = param_range(op, p)
        if p.type is registry.BOOL:
            params[p.name] = draw(st.booleans())
        elif p.type is registry.INT:
            params[p.name] = draw(st.integers(int(math.ceil(lo)), int(min(hi, 8))))
        elif p.type is registry.FLOAT:
            params[p.name] = draw(st.floats(lo, hi))
        elif p.type.width == 3:
            params[p.name] = draw(st.tuples(*[st.floats(lo, hi)] * 3))
    children = tuple(draw(valid_trees(depth=depth - 1)) for _ in op.inputs)
    return ir.Node(op.id, params, children)


@settings(max_examples=30, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(valid_trees())
def test_random_valid_trees_evaluate_the_same_in_glsl_and_numpy(tmp_path_factory, root):
    field = probe_field(root, tmp_path_factory.mktemp("fuzz"), width=24, band=12, slices=2)
    gpu, ref = field["gpu"]["distance"], field["numpy"]["distance"]
    scale = max(1.0, float(np.abs(ref).max()))
    # float32 over several ops: 1e-3 relative; an escape-time fractal's field jumps where the
    # escape count changes (its declared tolerance), and float32 may escape one step apart
    # from float64 (found: a Mandelbulb, power 4, bailout 4: 0 on the GPU, 0.013 in numpy)
    jumps = sum(n.definition.lipschitz_tolerance for n in ir.walk(root))
    allowed = 1e-3 * scale + jumps
    if not np.all(np.abs(gpu - ref) <= allowed):
        save_failure("fuzz_glsl_numpy", {"gpu": gpu, "numpy": ref}, ir.to_dict(root))
    assert np.all(np.abs(gpu - ref) <= allowed)


def test_random_trees_convert_or_fail_on_a_node_and_accepted_ones_compile():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    tree = bpy.data.node_groups.new("Fuzz", "SDFNodeTree")
    scene = SceneContext(frame=1.0, fps=24.0, object_matrix=lambda obj: registry.IDENTITY)
    programs: dict[str, codegen.Program] = {}
    outcomes = {"accepted": 0, "rejected": 0}

    @settings(
        max_examples=TREES, deadline=None, database=None, suppress_health_check=list(HealthCheck)
    )
    @given(tree_specs())
    def check(spec):
        _build(tree, spec)
        try:
            root = convert(tree, scene).root
        except TreeError as error:
            assert error.message
            assert error.node_name is None or error.node_name in tree.nodes
            outcomes["rejected"] += 1
            return
        outcomes["accepted"] += 1
        assert np.isfinite(codegen.pack_params(root)).all()  # no NaN ever reaches the GPU
        assert math.isfinite(ir.lipschitz(root))
        program = codegen.generate(root)
        programs.setdefault(program.key, program)

    check()
    assert outcomes["accepted"] > 50 and outcomes["rejected"] > 50  # both paths exercised
    assert len(programs) > 10  # distinct topologies among them (20 in one CI run)

    # Node-level fuzzing mostly finds small trees; deep random valid trees compile too.
    @settings(
        max_examples=300, deadline=None, database=None, suppress_health_check=list(HealthCheck)
    )
    @given(valid_trees())
    def collect(root):
        program = codegen.generate(root)
        programs.setdefault(program.key, program)

    collect()

    def compile_all():
        failures = []
        for program in programs.values():
            try:
                gpu_runtime.CompiledShader(program)
            except gpu_runtime.ShaderError as error:
                failures.append((program.key, str(error)))
        return failures

    (failures,) = run_in_gpu_context([compile_all])
    assert failures == [], failures[:3]
    assert len(programs) > 50  # many distinct topologies (exactly 100 in one run)
