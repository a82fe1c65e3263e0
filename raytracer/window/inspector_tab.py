"""The panel's Inspector tab: the pixel's ray tree as expandable nodes (imgui), beside the GPU's value."""

from __future__ import annotations

from typing import Any

from ..app.inspection import COLOURS, Inspection
from ..inspector.tree import RayNode, hit_lines, node_title, sky_line


def draw_tab(imgui: Any, app: Any, inspection: Inspection, push: Any) -> None:
    """The Inspector tab: the pixel's two values, the notes, Clear, and the tree as expandable nodes."""
    tree = inspection.tree
    if inspection.error:
        imgui.text_colored(imgui.ImVec4(1.0, 0.35, 0.3, 1.0), inspection.error)
    if tree is None:
        imgui.text_wrapped("right click on the image: the ray tree of that pixel (float64 reference)")
        return
    imgui.text(f"pixel ({tree.pixel[0]}, {tree.pixel[1]}) of {tree.size[0]}x{tree.size[1]}, {tree.rays} rays")
    imgui.same_line()
    if imgui.button("Clear"):
        push("inspect_clear")
    imgui.text(f"tree  {_rgb(tree.radiance)}")
    imgui.text(f"GPU   {_rgb(tree.gpu_radiance)}")
    imgui.text_wrapped(inspection.gpu_note)
    for note in tree.notes:
        imgui.text_wrapped(note)
    imgui.separator()
    _node(imgui, tree.root, "0")


def _node(imgui: Any, node: RayNode, path: str) -> None:
    colour = COLOURS[node.kind]
    imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(*colour, 1.0))
    opened = imgui.tree_node_ex(f"{node_title(node)}##{path}", imgui.TreeNodeFlags_.default_open if path == "0" else 0)
    imgui.pop_style_color()
    if not opened:
        return
    imgui.text_wrapped(f"origin {_rgb(node.origin)}  direction {_rgb(node.direction)} (1)")
    if node.hit is None:
        imgui.text_wrapped(sky_line(node))
    else:
        for line in hit_lines(node.hit):
            imgui.text_wrapped(line)  # long lines wrap at the panel's width instead of being cut
    for i, child in enumerate(node.children):
        _node(imgui, child, f"{path}.{i}")
    imgui.tree_pop()


def _rgb(v: Any) -> str:
    return "-" if v is None else "[" + ", ".join(f"{c:.5g}" for c in v) + "]"
