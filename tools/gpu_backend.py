"""Chooses the GPU backend (OpenGL or Vulkan) of the pip `bpy` module, for the test suite's
second run on Vulkan (`make test-vulkan`, Mesa's lavapipe on a machine without a GPU).

Why this way: the pip module has no supported switch for it. It parses no command line (so
Blender's `--gpu-backend vulkan` cannot be passed) and starts from factory preferences (so
`preferences.system.gpu_backend` and a saved userpref.blend are ignored). What Blender's
`--gpu-backend` does is two calls into its GPU module, before any GPU context exists:
`GPU_backend_type_selection_set_override(type)` then `GPU_backend_type_selection_detect()`
(source/blender/gpu/intern/gpu_context.cc). The module does not export them, but its static
symbol table (`nm bpy/__init__.so`) still names them, so this finds them there by their
C++-mangled names, adds the module's load address (from an exported symbol: PyInit_bpy) and
calls them through ctypes. `detect()` falls back to OpenGL silently where Vulkan does not
work, so `select_backend` reads the selection back and raises if it is not the one asked for.

Importing this module imports no bpy; `select_backend` does, and must run before anything
creates a GPU context (a render). Linux (ELF) only: that is where CI runs it."""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import mmap
import os
import struct
import sys

# GPUBackendType (source/blender/gpu/GPU_platform_backend_enums.h; eGPUBackendType in 4.5),
# the same values as preferences.system.gpu_backend's enum
BACKENDS = {"NONE": 0, "OPENGL": 1 << 0, "METAL": 1 << 1, "VULKAN": 1 << 3}

# Mangled-name prefixes: the argument's type is GPUBackendType in 5.0 and eGPUBackendType in
# 4.5, so the part after the function's name differs between versions
SET_OVERRIDE = b"_Z39GPU_backend_type_selection_set_override"
DETECT = b"_Z33GPU_backend_type_selection_detectv"
SELECTION_GET = b"_Z30GPU_backend_type_selection_getv"
ACTIVE_GET = b"_Z20GPU_backend_get_typev"  # the backend in use; NONE before the first context
ANCHOR = b"PyInit_bpy"  # exported: its address less its symbol value is the load address

ICD_FOLDERS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


class BackendError(RuntimeError):
    """The backend cannot be selected; the message says what is missing."""


def lavapipe_problem() -> str | None:
    """None where a Vulkan driver can be loaded: the Vulkan loader (libvulkan.so.1) and an
    installable client driver (lavapipe's lvp_icd.*.json, or any other ICD); else one line."""
    if ctypes.util.find_library("vulkan") is None:
        return (
            "the Vulkan loader libvulkan.so.1 is not installed "
            "(Debian: apt-get install libvulkan1 mesa-vulkan-drivers)"
        )
    if os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES"):
        return None  # the caller named its driver
    if not any(glob.glob(os.path.join(folder, "*.json")) for folder in ICD_FOLDERS):
        return (
            "no Vulkan driver is installed (no ICD json in /usr/share/vulkan/icd.d; Mesa's "
            "lavapipe, lvp_icd.*.json: apt-get install mesa-vulkan-drivers)"
        )
    return None


def module_path() -> str:
    """The pip module's shared object (bpy/__init__.so), without importing bpy."""
    import importlib.util

    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.origin:
        raise BackendError("the pip bpy module is not installed in this interpreter")
    return spec.origin


def symbol_values(path: str, prefixes: tuple[bytes, ...]) -> dict[bytes, int]:
    """The values (offsets from the load address) of the first defined function symbol whose
    name starts with each prefix (a `.cold` split part is skipped), from the ELF file's static
    (.symtab) and dynamic (.dynsym) symbol tables. -> {prefix: value} for those found."""
    found: dict[bytes, int] = {}
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as elf:
        if elf[:4] != b"\x7fELF" or elf[4] != 2:
            raise BackendError(f"{path} is not a 64-bit ELF file (this works on Linux only)")
        (shoff,) = struct.unpack_from("<Q", elf, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
        sections = [struct.unpack_from("<IIQQQQIIQQ", elf, shoff + i * shentsize)
                    for i in range(shnum)]  # fmt: skip
        for _name, kind, _flags, _addr, offset, size, link, _info, _align, entsize in sections:
            if kind not in (2, 11):  # SHT_SYMTAB, SHT_DYNSYM
                continue
            strings_at, strings_size = sections[link][4], sections[link][5]
            strings = elf[strings_at : strings_at + strings_size]
            # where each wanted name sits in the string table: symbols point there by offset
            wanted: dict[int, bytes] = {}
            for prefix in prefixes:
                at = strings.find(b"\0" + prefix)
                while at >= 0:
                    end = strings.index(b"\0", at + 1)
                    if not strings[at + 1 : end].endswith(b".cold"):
                        wanted[at + 1] = prefix
                    at = strings.find(b"\0" + prefix, end)
            if not wanted:
                continue
            for index in range(size // entsize):
                st_name, st_info, _other, shndx, value, _size = struct.unpack_from(
                    "<IBBHQQ", elf, offset + index * entsize
                )
                prefix = wanted.get(st_name)
                if prefix is not None and shndx != 0 and (st_info & 0xF) == 2:  # STT_FUNC
                    found.setdefault(prefix, value)
            if len(found) == len(prefixes):
                break
    return found


def select_backend(name: str) -> str:
    """Makes the pip bpy module start its GPU on `name` ('opengl' or 'vulkan'), as Blender's
    `--gpu-backend name` would; imports bpy. Call it before the first render. Raises
    BackendError naming what is missing: no Vulkan driver, a module without the functions,
    or a selection that did not take. -> the backend's enum name."""
    backend = name.upper()
    if backend not in ("OPENGL", "VULKAN"):
        raise BackendError(f"unknown GPU backend {name!r}: choose opengl or vulkan")
    if backend == "VULKAN":
        problem = lavapipe_problem()
        if problem:
            raise BackendError(f"cannot render on Vulkan: {problem}")
    import bpy  # noqa: F401  (loads the shared object whose functions are called below)

    path = module_path()
    names = (SET_OVERRIDE, DETECT, SELECTION_GET, ACTIVE_GET, ANCHOR)
    values = symbol_values(path, names)
    missing = [p.decode() for p in names if p not in values]
    if missing:
        raise BackendError(
            f"{path} does not name {', '.join(missing)} in its symbol tables (a stripped "
            "build, or another Blender version): the GPU backend cannot be chosen"
        )
    library = ctypes.CDLL(path)  # the same, already loaded object: dlopen returns its handle
    base = ctypes.cast(library.PyInit_bpy, ctypes.c_void_p).value - values[ANCHOR]

    def function(prefix: bytes, restype, *argtypes):
        return ctypes.CFUNCTYPE(restype, *argtypes)(base + values[prefix])

    names = {v: k for k, v in BACKENDS.items()}
    active = function(ACTIVE_GET, ctypes.c_uint32)()
    if active not in (BACKENDS["NONE"], BACKENDS[backend]):
        raise BackendError(
            f"too late to choose the {backend} backend: Blender already runs its GPU on "
            f"{names.get(active, active)} (choose before the first render)"
        )
    function(SET_OVERRIDE, None, ctypes.c_uint32)(BACKENDS[backend])
    function(DETECT, ctypes.c_bool)()
    chosen = function(SELECTION_GET, ctypes.c_uint32)()
    if chosen != BACKENDS[backend]:
        raise BackendError(
            f"asked Blender for the {backend} backend, it chose {names.get(chosen, chosen)} "
            "(it falls back where the driver does not work: see its log above)"
        )
    # Code that reads Blender's command line for the backend (as Blender's own `--gpu-backend`
    # would appear in sys.argv) sees the one chosen here
    if "--gpu-backend" not in sys.argv:
        sys.argv += ["--gpu-backend", backend.lower()]
    return backend


def prepare_session() -> None:
    """For a test session (tests/conftest.py), before anything renders: the backend
    SPHERETRACER_GPU_BACKEND asks for, if any."""
    if requested():
        select_backend(requested())


def requested() -> str | None:
    """The backend SPHERETRACER_GPU_BACKEND asks for ('opengl' or 'vulkan'), or None."""
    value = os.environ.get("SPHERETRACER_GPU_BACKEND", "").strip().lower()
    return value or None
