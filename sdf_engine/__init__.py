"""Spheretracer's engine. The core (registry, ops, ir, codegen, evaluate, camera, frame) never
imports bpy, gpu or mathutils; only `blender/` does."""
