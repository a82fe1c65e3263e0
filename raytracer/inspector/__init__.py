"""The ray inspector: the ray tree of one pixel with every term of the paper's equations, traced by
the float64 reference's own functions (trace), and its nodes, text and JSON (tree).  No GL."""

from .trace import inspect_scene
from .tree import (
    FORMAT,
    VERSION,
    EnvLookup,
    EnvSampleTerm,
    Hit,
    LightTerm,
    LocalTerm,
    RayNode,
    RayTree,
    hit_lines,
    node_title,
    sky_line,
)

__all__ = [
    "FORMAT",
    "VERSION",
    "EnvLookup",
    "EnvSampleTerm",
    "sky_line",
    "Hit",
    "LightTerm",
    "LocalTerm",
    "RayNode",
    "RayTree",
    "hit_lines",
    "inspect_scene",
    "node_title",
]
