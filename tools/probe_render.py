import importlib.util, sys, time
spec = importlib.util.spec_from_file_location("spheretracer", "/work/main/__init__.py", submodule_search_locations=["/work/main"])
m = importlib.util.module_from_spec(spec); sys.modules["spheretracer"] = m; spec.loader.exec_module(m)
import bpy
m.register()
from spheretracer.sdf_engine import ir
from spheretracer.node_tree.build import build_tree
n = ir.node
root = n("union",
    n("material", n("transform", n("sphere", radius=1.0), location=(0,0,1)), base_color=(0.8,0.1,0.1), reflectivity=0.3),
    n("smooth_union", n("transform", n("box", half_size=(0.5,0.5,0.5)), location=(2,0,0.5)), n("plane"), k=0.3))
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.render.engine = "SPHERETRACER"
sc.sdf.node_tree = build_tree("Scene", root)
cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam")); sc.collection.objects.link(cam); sc.camera = cam
cam.location = (6, -6, 4); cam.rotation_euler = (1.1, 0, 0.785)
l = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN')); sc.collection.objects.link(l); l.rotation_euler=(0.6,0.2,0.5); l.data.energy=3; l.data.angle=0.05
w = bpy.data.worlds.new("W"); sc.world = w; w.color = (0.1,0.12,0.15)
sc.render.resolution_x = 640; sc.render.resolution_y = 360; sc.render.resolution_percentage = 100
sc.view_layers[0].use_pass_z = True
sc.render.filepath = "/tmp/probe/r.png"
t = time.time(); bpy.ops.render.render(write_still=True); print("render", time.time()-t)
