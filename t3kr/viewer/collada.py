"""Collada documents as a replay embeds them: the images they refer to, and one document per geometry.

Text-only helpers of `t3kr.viewer.serial_drawing` (which re-exports them): meshcat 0.3.2 merges
the nodes of a file into one geometry and loses the materials of a node that has several, so a
file is sent as one document per geometry it places.
"""

from __future__ import annotations

import copy
import re
import xml.etree.ElementTree as ElementTree
from typing import cast

__all__ = ["collada_images", "collada_parts"]


def collada_images(text: str) -> list[str]:
    """The image files that a Collada document refers to (`<library_images>`' `init_from`)."""
    images = []
    for library in re.findall(r"<library_images\b[^>]*>(.*?)</library_images>", text, re.S):
        images += [name.strip() for name in re.findall(r"<init_from>(.*?)</init_from>", library, re.S)]
    return images


def collada_parts(text: str) -> list[str]:
    """A Collada document as one document per geometry that its scene places, or itself.

    Part k keeps the whole document but the k-th `<instance_geometry>` of the visual
    scenes (its node and the nodes above it, with their transforms) and, of the library
    of geometries, the one it places: drawn together, the parts are the document. A
    document that places one geometry or none, that instances nodes or controllers, or
    that is not well-formed XML, is returned whole.
    """
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError:
        return [text]
    # Tags in the document's namespace are written back unprefixed, under the root's xmlns
    # (ElementTree would prefix them, and three.js's loader reads unprefixed names).
    namespace = root.tag[1:].split("}")[0] if root.tag.startswith("{") else None
    for element in root.iter():
        if namespace is not None and element.tag.startswith(f"{{{namespace}}}"):
            element.tag = element.tag.split("}", 1)[1]
    if namespace is not None:
        root.set("xmlns", namespace)
    scenes = root.find("library_visual_scenes")
    instances = list(scenes.iter("instance_geometry")) if scenes is not None else []
    if len(instances) <= 1 or root.find("library_geometries") is None:
        return [text]
    if any(root.iter("instance_node")) or any(root.iter("instance_controller")):
        return [text]
    parts = []
    for keep in range(len(instances)):
        part = copy.deepcopy(root)
        parents = {child: parent for parent in part.iter() for child in parent}
        # A copy of root, which has both libraries (checked above).
        placed = list(cast(ElementTree.Element, part.find("library_visual_scenes")).iter("instance_geometry"))
        for k, instance in enumerate(placed):
            if k != keep:
                parents[instance].remove(instance)
        wanted = placed[keep].get("url", "").lstrip("#")
        geometries = cast(ElementTree.Element, part.find("library_geometries"))
        for geometry in list(geometries):
            if geometry.tag == "geometry" and geometry.get("id") != wanted:
                geometries.remove(geometry)
        parts.append(ElementTree.tostring(part, encoding="unicode"))
    return parts
