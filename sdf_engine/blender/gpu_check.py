"""Before a headless render: can Blender make a GPU context? On Linux with the OpenGL backend
Blender makes it through EGL, and a broken EGL aborts the whole process inside Blender (a
libepoxy assertion), so the engine asks EGL first, through ctypes, without touching Blender's
gpu module. Everywhere else (Windows' WGL, macOS' Metal, Vulkan on any system) Blender's own
context creation decides, and the render reports a context it could not make
(`context_problem`). SPHERETRACER_EGL names another libEGL."""

from __future__ import annotations

import ctypes
import os
import sys

EGL_DEFAULT_DISPLAY = 0
EGL_PLATFORM_SURFACELESS_MESA = 0x31DD
EGL_NONE = 0x3038
EGL_RENDERABLE_TYPE = 0x3040
EGL_SURFACE_TYPE = 0x3033
EGL_PBUFFER_BIT = 0x0001
EGL_OPENGL_BIT = 0x0008
EGL_OPENGL_API = 0x30A2
EGL_CONTEXT_MAJOR_VERSION = 0x3098
EGL_CONTEXT_MINOR_VERSION = 0x30FB
EGL_CONTEXT_OPENGL_PROFILE_MASK = 0x30FD
EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT = 0x0001


def _attributes(*values: int):
    return (ctypes.c_int32 * len(values))(*values)


def _display(egl):
    """The surfaceless display (how headless Blender and Mesa meet), else the default one."""
    get_proc = egl.eglGetProcAddress
    get_proc.restype = ctypes.c_void_p
    get_proc.argtypes = [ctypes.c_char_p]
    address = get_proc(b"eglGetPlatformDisplayEXT")
    if address:
        platform_display = ctypes.CFUNCTYPE(
            ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p
        )(address)
        display = platform_display(EGL_PLATFORM_SURFACELESS_MESA, None, None)
        if display:
            return display
    egl.eglGetDisplay.restype = ctypes.c_void_p
    egl.eglGetDisplay.argtypes = [ctypes.c_void_p]
    return egl.eglGetDisplay(EGL_DEFAULT_DISPLAY)


_RESULTS: dict[str, str | None] = {}


def selected_backend(argv: list[str] | None = None, preference: str = "OPENGL") -> str:
    """The backend Blender starts with, as an enum name of `preferences.system.gpu_backend`:
    `--gpu-backend NAME` on its command line (Blender's own sys.argv holds it) overrides the
    preference, as it does in Blender."""
    argv = sys.argv if argv is None else argv
    for i, arg in enumerate(argv[:-1]):
        if arg == "--gpu-backend":
            return argv[i + 1].upper()
    return preference.upper()


def needs_egl_probe(platform: str, backend: str) -> bool:
    """Whether a headless Blender makes its context through EGL: only on Linux (and the BSDs)
    with OpenGL. Windows makes OpenGL contexts with WGL, macOS has only Metal, and Vulkan
    needs no window system at all; probing libEGL.so.1 there refused every render."""
    return backend == "OPENGL" and not platform.startswith(("win", "cygwin", "darwin"))


def headless_problem(platform: str, backend: str) -> str | None:
    """None where a headless render may start; else one line saying what is missing."""
    return missing_gpu() if needs_egl_probe(platform, backend) else None


def context_problem() -> str | None:
    """Inside RenderEngine.render: None if Blender made the GPU context the render asked for;
    else one line. Where no probe ran (or a driver failed after it), Blender prints why in
    its log and leaves the gpu module unusable; this says so instead of a later traceback."""
    import gpu

    try:
        gpu.platform.backend_type_get()
    except SystemError as error:
        backend = selected_backend()
        return (
            f"no usable GPU: Blender could not create a GPU context ({backend} backend on "
            f"{sys.platform}: {error}); its log above says why; install or update the GPU "
            "driver, or choose another backend (Preferences > System > Backend)"
        )
    return None


def missing_gpu(library: str | None = None) -> str | None:
    """None if EGL can make an OpenGL 4.3 core context; else one line saying what is missing.
    Asked once per library and process: the answer does not change while Blender runs."""
    name = library or os.environ.get("SPHERETRACER_EGL", "libEGL.so.1")
    if name not in _RESULTS:
        _RESULTS[name] = _probe(name)
    return _RESULTS[name]


def _probe(name: str) -> str | None:
    try:
        egl = ctypes.CDLL(name)
    except OSError:
        return (
            f"no usable GPU: {name} (EGL) is not installed; headless rendering needs EGL with "
            "a GPU driver or Mesa's llvmpipe (Debian: libegl1 libgl1-mesa-dri)"
        )
    display = _display(egl)
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    if not display or not egl.eglInitialize(display, None, None):
        return (
            f"no usable GPU: {name} found no display to render on (no GPU driver, and no "
            "Mesa llvmpipe: Debian libgl1-mesa-dri)"
        )
    # why no eglTerminate: the display is the process's one, which Blender's GPU context uses
    # too; terminating it took Blender's context down with ours (seen in the test suite)
    egl.eglBindAPI(EGL_OPENGL_API)
    config, count = ctypes.c_void_p(), ctypes.c_int32()
    egl.eglChooseConfig.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_int32, ctypes.c_void_p]
    # why pbuffer: the surfaceless platform has no window configurations (the default)
    attributes = _attributes(
        EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE
    )
    chosen = egl.eglChooseConfig(display, attributes, ctypes.byref(config), 1, ctypes.byref(count))
    if not chosen or count.value < 1:
        return "no usable GPU: EGL offers no OpenGL configuration (only OpenGL ES?)"
    egl.eglCreateContext.restype = ctypes.c_void_p
    egl.eglCreateContext.argtypes = [ctypes.c_void_p] * 4
    version = _attributes(
        EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
        EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE,
    )  # fmt: skip
    context = egl.eglCreateContext(display, config, None, version)
    if not context:
        return "no usable GPU: the driver has no OpenGL 4.3 core context, which Blender needs"
    egl.eglDestroyContext.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    egl.eglDestroyContext(display, context)
    return None
