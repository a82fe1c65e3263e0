"""`egl-device`: an EGL display on one enumerated device (EGL_EXT_device_enumeration + EGL_EXT_platform_device).

This is how MuJoCo (MUJOCO_GL=egl, MUJOCO_EGL_DEVICE_ID) and pyrender reach an NVIDIA GPU with no
display: list the devices with eglQueryDevicesEXT, then eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT,
device).  Hardware devices come first, in EGL's order; Mesa's software device (its extension string
holds EGL_MESA_device_software) comes last.  `--gpu N` / RAYTRACER_EGL_DEVICE=N picks device N of
EGL's own list (the numbering `--info` prints), with no fallback.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

from ..errors import GLEnvironmentError, UserError
from .egl import EglContext, describe, egl_module
from .hints import install_hint

EGL_PLATFORM_DEVICE_EXT = 0x313F
EGL_DRM_DEVICE_FILE_EXT = 0x3233
EGL_DRM_RENDER_NODE_FILE_EXT = 0x3377
EGL_CUDA_DEVICE_NV = 0x323A  # EGL_NV_device_cuda: the device's CUDA ordinal (eglQueryDeviceAttribEXT)
MAX_DEVICES = 32


@dataclass(frozen=True)
class Device:
    """One entry of eglQueryDevicesEXT's list."""

    index: int  # its place in EGL's list: what --gpu N names
    extensions: tuple[str, ...]
    path: str | None = None  # the DRM node, where the driver says
    handle: object = None  # the EGLDeviceEXT (None in tests' fake lists)
    cuda: int | None = None  # EGL_CUDA_DEVICE_NV where the driver has it (NVIDIA), else None

    @property
    def software(self) -> bool:
        """Whether this is Mesa's software device (llvmpipe)."""
        return "EGL_MESA_device_software" in self.extensions

    def describe(self) -> str:
        """The device as messages and --info name it: 'EGL device N (hardware, NVIDIA, /dev/dri/...)'."""
        what = ["software" if self.software else "hardware"]
        if "EGL_NV_device_cuda" in self.extensions:
            what.append("NVIDIA")
        if self.path:
            what.append(self.path)
        return f"EGL device {self.index} ({', '.join(what)})"


def order(devices: list[Device], gpu: int | None = None) -> list[Device]:
    """The devices to try, best first: `gpu` alone if given, else hardware in EGL's order, software last."""
    if gpu is not None:
        if not 0 <= gpu < len(devices):
            listed = "; ".join(d.describe() for d in devices) or "none"
            raise UserError(f"--gpu / RAYTRACER_EGL_DEVICE = {gpu}: EGL lists {len(devices)} device(s): {listed}")
        return [devices[gpu]]
    return sorted(devices, key=lambda d: d.software)  # sorted() is stable: EGL's order within each kind


def enumerate_devices() -> list[Device]:
    """EGL's device list; an EGL without device enumeration is a GLEnvironmentError."""
    EGL = egl_module()
    try:
        from OpenGL.EGL.EXT.device_enumeration import eglQueryDevicesEXT
        from OpenGL.EGL.EXT.device_query import eglQueryDeviceStringEXT

        count = EGL.EGLint()
        handles = (EGL.EGLDeviceEXT * MAX_DEVICES)()
        if not eglQueryDevicesEXT(MAX_DEVICES, handles, ctypes.pointer(count)):
            raise GLEnvironmentError("egl-device: eglQueryDevicesEXT failed")
    except GLEnvironmentError:
        raise
    except Exception as e:  # no EGL_EXT_device_enumeration: PyOpenGL raises NullFunctionError or EGLError
        raise GLEnvironmentError(
            f"egl-device: EGL cannot list devices ({describe(e)}); {install_hint('egl')}"
        ) from None

    def string(handle, name: int) -> str | None:
        try:
            value = eglQueryDeviceStringEXT(handle, name)
        except Exception:  # EGL_BAD_PARAMETER: the device does not have that string
            return None
        return value.decode(errors="replace") if value else None

    devices = []
    for i in range(count.value):
        h = handles[i]
        ext = tuple((string(h, EGL.EGL_EXTENSIONS) or "").split())
        path = None
        if "EGL_EXT_device_drm_render_node" in ext:
            path = string(h, EGL_DRM_RENDER_NODE_FILE_EXT)
        if path is None and "EGL_EXT_device_drm" in ext:
            path = string(h, EGL_DRM_DEVICE_FILE_EXT)
        devices.append(Device(i, ext, path, h, _cuda_ordinal(h) if "EGL_NV_device_cuda" in ext else None))
    return devices


def _cuda_ordinal(handle) -> int | None:
    """The device's EGL_CUDA_DEVICE_NV attribute, or None where the query fails."""
    try:
        from OpenGL.EGL.EXT.device_query import eglQueryDeviceAttribEXT

        value = (ctypes.c_int64 * 1)(-1)  # EGLAttrib: an intptr_t
        if eglQueryDeviceAttribEXT(handle, EGL_CUDA_DEVICE_NV, value):
            return int(value[0])
    except Exception:  # no eglQueryDeviceAttribEXT in this EGL or PyOpenGL
        pass
    return None


def device_for_cuda(devices: list[Device], cuda_visible: str | None, gpu: int | None) -> tuple[int | None, str | None]:
    """The EGL device of the CUDA device a scheduler gave this process, as (--gpu index, warning).

    Ray (and SLURM, Kubernetes' device plugin) hand a worker its GPU as CUDA_VISIBLE_DEVICES, which
    EGL's enumeration does not follow (NVIDIA/cuda-python#2865, google-deepmind/mujoco#3245).  The
    driver reports CUDA ordinals relative to that variable (RLinf/RLinf#1458), so the worker's GPU is
    the EGL device whose EGL_CUDA_DEVICE_NV is 0, the first visible ordinal.  Devices without the
    attribute (Mesa, other vendors) are skipped; if none has it, `gpu` (--gpu N) stands, with a warning.
    No variable, or an empty one, leaves `gpu` as it is and says nothing."""
    if cuda_visible is None or not cuda_visible.strip():
        return gpu, None
    for d in devices:
        if d.cuda == 0:
            return d.index, None
    fallback = f"EGL device {gpu} (--gpu)" if gpu is not None else "EGL's default device order"
    return gpu, (
        f"warning: CUDA_VISIBLE_DEVICES={cuda_visible}: no EGL device reports a CUDA ordinal "
        f"(EGL_CUDA_DEVICE_NV) of 0; using {fallback}"
    )


def gpu_for_this_process(gpu: int | None = None) -> tuple[int | None, str | None]:
    """device_for_cuda over this process's EGL devices and CUDA_VISIBLE_DEVICES (a farm worker's choice)."""
    import os

    visible = os.environ.get("CUDA_VISIBLE_DEVICES")
    if visible is None or not visible.strip():
        return gpu, None
    return device_for_cuda(enumerate_devices(), visible, gpu)


class DeviceContext(EglContext):
    """A context on the EGL display of one enumerated device."""

    backend = "egl-device"

    def __init__(self, device: Device) -> None:
        self._device = device
        super().__init__()
        self.device = device.describe()

    def make_display(self):
        """The device's display (EGL_PLATFORM_DEVICE_EXT)."""
        return self._egl.eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, self._device.handle, None)


def open_context(gpu: int | None = None) -> DeviceContext:
    """A context on the best device that initialises (or on device `gpu`); the others tried are in `notes`."""
    devices = enumerate_devices()
    if not devices:
        raise GLEnvironmentError(f"egl-device: EGL lists no devices; {install_hint('egl')}")
    tried = []
    for device in order(devices, gpu):
        try:
            ctx = DeviceContext(device)
        except GLEnvironmentError as e:
            tried.append(f"{device.describe()}: {e}")
            continue
        ctx.notes = tuple(tried)
        ctx.hardware_listed = tuple(d.describe() for d in devices if not d.software)
        return ctx
    raise GLEnvironmentError("egl-device: no device gave a context: " + "; ".join(tried))
