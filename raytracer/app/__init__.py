"""The application: `Application` and its GL-free parts, written against the interfaces of
protocols.py (the window, the renderer and the frame sources are handed in).  No GL in this package."""

from .application import MAX_SAMPLES, MOTION_FRAME_MS, TITLE, Application, AppOptions

__all__ = ["MAX_SAMPLES", "MOTION_FRAME_MS", "TITLE", "AppOptions", "Application"]
