"""The model: the frozen Scene, its rules and limits, the loader and writer, the fly camera, the
sample schedule and image files.  Imports nothing above it: no GL, no application."""
