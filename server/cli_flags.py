"""Command-line flags made from the render schema, so the CLI can't drift from the API.

Every leaf field of ``RenderParams`` becomes one flag named by its dotted path
(``outline.silhouette.width`` -> ``--outline-silhouette-width``), with the field's description,
default and choices as its help; every optional part (``specular``, ``outline.crease``...) gets an
``on``/``off`` flag. A few short names people already type (``--yaw``, ``--size``) are aliases.
Values are parsed only as far as JSON goes: the schema does the checking, with the API's words.
"""

import argparse
import json
import typing
from typing import Any, Literal

from pydantic import BaseModel

from renderer.render.params import LINE_KINDS, fields_of, is_model, unwrap

#: short spellings kept from earlier versions of the CLI
ALIASES = {
    "size": ["--size"],
    "background": ["--background"],
    "shading": ["--shading"],
    "mapping": ["--mapping"],
    "camera.yaw": ["--yaw"],
    "camera.pitch": ["--pitch"],
    "camera.zoom": ["--zoom"],
    "camera.fov": ["--fov"],
    "camera.up": ["--up"],
    "light.direction": ["--light"],
    "outline.silhouette.width": ["--silhouette"],
    "outline.crease.width": ["--crease"],
    "outline.crease.angle": ["--crease-angle"],
    "outline.material.width": ["--material-lines"],
    "quality": ["--quality"],
}


def _choices(annotation: Any) -> list | None:
    if typing.get_origin(annotation) is Literal:
        return list(typing.get_args(annotation))
    return None


def _help(info, annotation: Any) -> str:
    parts = [info.description or ""]
    choices = _choices(annotation)
    if choices:
        parts.append("one of " + ", ".join(str(c) for c in choices))
    default = info.get_default(call_default_factory=True)
    if isinstance(default, BaseModel):
        default = "on"
    elif default is None:
        default = "off" if is_model(unwrap(info.annotation)[0]) else None
    if default is not None:
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        parts.append(f"default {shown}")
    return "; ".join(p for p in parts if p).replace("%", "%%")


def add_render_flags(parser: argparse.ArgumentParser, model: type[BaseModel]) -> None:
    group = parser.add_argument_group("render parameters (the API's render fields)")
    for path, info, annotation, is_part in fields_of(model):
        flag = "--" + path.replace(".", "-").replace("_", "-")
        if is_part:
            group.add_argument(
                flag,
                dest=f"part:{path}",
                choices=["on", "off"],
                default=argparse.SUPPRESS,
                help=f"{info.description or path}; default "
                f"{'off' if info.default is None else 'on'}",
            )
            continue
        group.add_argument(
            flag,
            *ALIASES.get(path, []),
            dest=f"field:{path}",
            default=argparse.SUPPRESS,
            metavar=path.rsplit(".", 1)[-1].upper(),
            help=_help(info, annotation),
        )
    group.add_argument(
        "--ortho",
        dest="field:camera.projection",
        action="store_const",
        const="orthographic",
        default=argparse.SUPPRESS,
        help="orthographic projection (same as --camera-projection orthographic)",
    )
    group.add_argument(
        "--line-color",
        dest="line_color",
        default=argparse.SUPPRESS,
        metavar="HEX",
        help="the colour of every kind of line",
    )


def _value(text: str) -> Any:
    """A flag's text as JSON where it is JSON (numbers, true/false), lists from "1,2,3" or
    "512x512", and plain text otherwise; the schema decides whether it fits."""
    if text in ("on", "off"):
        return text == "on"
    for sep in (",", "x"):
        parts = text.split(sep)
        if len(parts) > 1 and all(_is_number(p) for p in parts):
            return [json.loads(p) for p in parts]
    try:
        value = json.loads(text)
    except ValueError:
        return text
    return value if isinstance(value, int | float | bool) else text


def _is_number(text: str) -> bool:
    try:
        return isinstance(json.loads(text), int | float)
    except ValueError:
        return False


def _put(doc: dict, path: str, value: Any) -> None:
    *parents, leaf = path.split(".")
    node = doc
    for key in parents:
        child = node.get(key)
        if not isinstance(child, dict):
            # A part switched on by one of its fields starts from its defaults.
            child = {}
            node[key] = child
        node = child
    node[leaf] = value


def apply_render_flags(args: argparse.Namespace, request: dict) -> dict:
    """The request (from --params, or empty) with every flag given on the command line set."""
    doc = json.loads(json.dumps(request))
    given = vars(args)
    for dest, value in given.items():
        if dest.startswith("part:"):
            path = dest[5:]
            if value == "off":
                _put(doc, path, False)
            elif not isinstance(_get(doc, path), dict):  # on: keep what --params set
                _put(doc, path, True)
    for dest, value in given.items():
        if dest.startswith("field:"):
            _put(doc, dest[6:], _value(value) if isinstance(value, str) else value)
    if "line_color" in given:
        for kind in LINE_KINDS:
            line = _get(doc, f"outline.{kind}")
            # Colour the lines that are drawn; don't switch on one that is off.
            on = (line is _MISSING and kind != "boundary") or line is True or isinstance(line, dict)
            if on:
                _put(doc, f"outline.{kind}.color", given["line_color"])
    return doc


def flag_for(args: argparse.Namespace, field: str | None) -> str | None:
    """The flag the user typed for a field an error names (``size[0]`` -> ``--size``)."""
    if not field:
        return None
    path = field.split("[", 1)[0]
    given = vars(args)
    if f"field:{path}" not in given:
        return None
    return "--" + (ALIASES.get(path) or ["--" + path.replace(".", "-").replace("_", "-")])[0][2:]


_MISSING = object()


def _get(doc: dict, path: str) -> Any:
    node: Any = doc
    for key in path.split("."):
        if not isinstance(node, dict) or key not in node:
            return _MISSING
        node = node[key]
    return node
