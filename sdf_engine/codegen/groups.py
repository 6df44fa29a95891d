"""Codegen's functions of a Join's group (joins.py): its body once, at the instance whose
values start at a data row, for the distance and for the surface, and the search over the
group's grid for the two nearest candidates. program.py emits them before sdf_map. Imports
emitter.py and ir, joins, registry."""

from __future__ import annotations

from .. import ir, joins
from ..registry import Kind
from .emitter import INHERITED_SURFACE, _Emitter, _function, _menu_literal, _read


def _group_functions(
    group: joins.Group,
    headers: dict[int, int],
    scene_args: dict,
    scene_materials: list[ir.Node],
    scene_rows: list[str],
    plan: joins.Plan,
) -> str:
    """A group's body at the instance whose values start at `row`: `float sdf_group<i>_at(vec3
    p, int row)` and `SdfSurface sdf_group<i>_surface(vec3 p, vec3 q, int row, out float
    inherited)` (the share of the surface that is the caller's context's); and the grid
    search `vec2 sdf_group<i>(vec3 p, out ivec2 who)`: the two nearest candidates' distances
    (the fallback c R where there are fewer, joins.py) and their instance indices (-1: none)."""
    g, header = group.index, headers[group.index]
    layout, material_row, _ = joins.template_layout(group)
    value = f"sdf_group{g}_value"
    args = {
        id(n): [_read(a, f"{value}(row + {off})", _menu_literal(n, a)) for a, off in slots]
        for n, slots in layout
    }
    if group.points is None:  # the instances' Material nodes: their indices are values
        materials = [n for n, _ in layout if n.definition.kind is Kind.MATERIAL]
        ids = [
            f"int(sdf_data(row + {material_row + i // 4}).{'xyzw'[i % 4]})"
            for i in range(len(materials))
        ]
        first = {id(n): slots[0][1] for n, slots in layout if slots}
        rows, read = [f"row + {first[id(n)]}" for n in materials], value
        # Joins inside the instances have inline members only (joins._plan): no box tests
        # (the instances' values are rows, not block slots)
        nested = (plan, None, None)
    else:  # one input at every point: it reads its own slots, its materials are the scene's,
        # and Joins in it are the scene's (no box tests: their units differ per point)
        args = {**scene_args, **args}
        materials = scene_materials
        ids = [str(i + 1) for i in range(len(materials))]
        rows, read = scene_rows, "SDF_PV"
        nested = (plan, None, headers)
    distance = _function(
        f"float sdf_group{g}_at(vec3 p, int row)",
        _Emitter(False, args, materials, ids, *nested),
        group.template,
        INHERITED_SURFACE,
    )
    # p: the world point (a Material's world-space pattern reads it), q: the Join's point
    surface = _function(
        f"SdfSurface sdf_group{g}_surface(vec3 p, vec3 q, int row, out float inherited)",
        _Emitter(True, args, materials, ids, *nested, rows, read, fallback=-1),
        group.template,
        INHERITED_SURFACE,
        point="q",
        inherited="inherited",
    )
    cut = "m.y" if group.smooth else "m.x"
    keep = "else if (d < m.y) { who.y = i; m.y = d; }" if cut == "m.y" else ""
    h = [f"SDF_P({header + i})" for i in range(joins.HEAD_SLOTS)]
    test = """
        vec4 ball = sdf_data(row);
        if (h1.w * (length(p - ball.xyz) - ball.w) >= max(CUT, 0.0)) {
            continue;  // its bound is no nearer than what it would have to beat
        }""".replace("CUT", cut)
    search = f"""vec2 sdf_group{g}(vec3 p, out ivec2 who) {{
    vec4 h0 = {h[0]}, h1 = {h[1]}, h2 = {h[2]}, h3 = {h[3]};
    // the first level exact beyond the caller's slack, in the Join's units, or the coarsest
    // grid; all instances for plain tracing (joins.level_of)
    int levels = int(h0.y);
    float need = (sdf_slack + h3.y) / max(h3.z, 1e-30) / h0.z;
    int grid = levels - 1;  // (not `level`: a name Metal's texture functions use)
    if (sdf_slack < {joins.EVERYTHING:g}) {{
        grid = min(max(int(ceil(log2(max(need, 1.0)))), 0), max(levels - 2, 0));
    }}
    int at = {header + joins.HEAD_SLOTS} + {joins.LEVEL_ROWS} * grid;
    vec4 l0 = SDF_P(at), l1 = SDF_P(at + 1), l2 = SDF_P(at + 2), l3 = SDF_P(at + 3);
    vec3 q = max(h1.xyz - p, p - h2.xyz);
    vec2 m = vec2(h1.w * max(length(max(q, 0.0)), l0.w));
    vec3 cell = floor((p - l0.xyz) / l1.xyz);
    int always = int(h2.w);
    int count = always;
    int start = 0;
    if (all(greaterThanEqual(cell, vec3(0.0))) && all(lessThan(cell, l2.xyz))) {{
        vec4 e = sdf_data(int(l3.x) + int(cell.x + l2.x * (cell.y + l2.y * cell.z)));
        start = int(e.x) - always;
        count += int(e.y);
    }}
    who = ivec2(-1);
    int lists = int(l3.y), values = int(h0.w), stride = int(h3.x);
    vec4 listed = vec4(0.0);  // LIST_WIDTH indices a row: one fetch for four candidates
    for (int j = 0; j < count; j++) {{
        int e = j < always ? j : start + j;
        if (j == 0 || j == always || (e & 3) == 0) {{
            listed = sdf_data(lists + (e >> 2));
        }}
        int i = int(listed[e & 3]);
        int row = values + i * stride;{test if joins.culled(group) else ""}
        float d = sdf_group{g}_at(p, row);
        if (d < m.x) {{ who = ivec2(i, who.x); m = vec2(d, m.x); }} {keep}
    }}
    return m;
}}
"""
    # (the material indices and balls are read unmixed: the same at both times)
    reader = f"vec4 {value}(int i) {{\n    return SDF_DM(i, SDF_P({header}).x);\n}}\n"
    return reader + distance + "\n" + surface + "\n" + search
