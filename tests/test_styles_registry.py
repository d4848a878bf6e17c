"""The style registry (renderer/render/styles.py SPECS): every style kind of the request has a
spec, the shaders name styles only by the defines generated from it, validating a request
decodes no image (and imports neither Pillow nor the formats), and what a style's texture
costs is refused before any work, naming the field.
"""

import base64
import io
import re
import subprocess
import sys
import time
import typing
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from renderer.errors import LimitError
from renderer.render import cost, styles
from renderer.render.params import ParamsError, RenderParams, Style

SHADERS = Path(styles.__file__).resolve().parents[1] / "shaders"


def union_models() -> dict[str, type]:
    """The request's style union, by kind, read from its annotation (not from the registry)."""
    models = typing.get_args(typing.get_args(Style)[0])
    return {typing.get_args(m.model_fields["kind"].annotation)[0]: m for m in models}


def test_every_style_kind_in_the_request_has_a_spec_with_its_model():
    kinds = union_models()
    assert len(kinds) >= 5
    assert set(styles.SPECS) == set(kinds)
    for kind, model in kinds.items():
        assert styles.SPECS[kind].model is model, kind
        assert styles.SPECS[kind].kind == kind


def test_codes_and_defines_come_from_the_registry():
    assert styles.CODES["cel"] == 0  # cel compiles no style code
    assert sorted(styles.CODES.values()) == list(range(len(styles.SPECS)))
    d = styles.defines("hatching")
    assert d["STYLE"] == d["STYLE_HATCHING"] == styles.CODES["hatching"]
    assert {k for k in d if k != "STYLE"} == {f"STYLE_{k.upper()}" for k in styles.SPECS}


def test_no_shader_names_a_style_by_its_number():
    offenders = [
        f"{path.name}:{n}: {line.strip()}"
        for path in sorted(SHADERS.iterdir())
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if re.search(r"STYLE\s*[!=]=\s*\d", line)
    ]
    assert offenders == []
    # ... and the composite does test the generated names
    assert "#if STYLE == STYLE_CEL" in (SHADERS / "composite.frag").read_text()


def test_every_spec_has_its_glsl_chunk_and_every_chunk_a_spec():
    chunks = {spec.glsl for spec in styles.SPECS.values() if spec.glsl is not None}
    assert chunks == {p.name for p in SHADERS.glob("style_*.glsl")}
    for kind, spec in styles.SPECS.items():
        if spec.glsl is None:
            assert kind == "cel"
            continue
        text = (SHADERS / spec.glsl).read_text()
        assert "vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s)" in text, kind
        if spec.sampler is not None:  # the texture's sampler is declared where it is read
            assert re.search(rf"uniform sampler2D\w* {spec.sampler};", text), kind


def test_every_spec_gives_its_uniforms_and_texture():
    table = np.linspace(0, 1, 32 * 4).reshape(32, 4)
    for kind, spec in styles.SPECS.items():
        params = RenderParams.from_dict({"style": kind})
        u = styles.uniforms(params.style)
        if spec.sampler is not None:
            assert u[spec.sampler] == 3
        text = (SHADERS / spec.glsl).read_text() if spec.glsl else ""
        common = (SHADERS / "styles.glsl").read_text()
        for name in u:  # every uniform a spec sets is declared by its shader code
            assert re.search(rf"uniform \w+ {name}\b", text + common), (kind, name)
        made = styles.texture(params, table)
        assert (made is None) == (spec.texture is None or kind == "textured"), kind


# --- validating a request: no decoding, no Pillow, no formats --------------------------------


def _png(pixels: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()


def _url(data: bytes, media: str = "image/png") -> str:
    return f"data:{media};base64," + base64.b64encode(data).decode()


def _damaged_png(side: int = 16) -> bytes:
    """A PNG whose header and chunks are whole but whose IDAT is not zlib data."""
    data = bytearray(_png(np.zeros((side, side), np.uint8)))
    i = data.index(b"IDAT") + 4
    n = int.from_bytes(data[i - 8 : i - 4], "big")
    data[i : i + n] = b"\x00" * n
    crc = zlib.crc32(bytes(data[i - 4 : i + n]))
    data[i + n : i + n + 4] = crc.to_bytes(4, "big")
    return bytes(data)


def test_validating_a_request_imports_neither_pillow_nor_the_formats():
    image = _url(_png(np.full((8, 8), 40, np.uint8)))
    code = f"""
import sys
from renderer.render.params import RenderParams, RenderRequest
RenderParams.from_dict({{"style": {{"kind": "textured", "image": {image!r}}}}})
RenderParams.from_dict({{"style": {{"kind": "matcap", "size": 64}}, "target": True}})
RenderRequest.model_validate({{"mesh": "sphere", "style": "hatching"}})
loaded = [m for m in ("PIL", "renderer.formats", "renderer.render.styles") if m in sys.modules]
print(loaded)
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_params_imports_nothing_that_imports_it_back():
    """The params <-> styles cycle is gone: params and what it imports never import styles,
    lazily or not (a walk of their source, every import statement)."""
    root = Path(styles.__file__).resolve().parents[2]
    for module in ("renderer/render/params.py", "renderer/render/pattern.py"):
        text = (root / module).read_text()
        imports = re.findall(
            r"^\s*(?:from|import) (renderer[\w.]*)(?: import ([\w, ]+))?", text, re.M
        )
        named = {
            f"{m}.{n.strip()}" if n else m for m, names in imports for n in (names or "").split(",")
        }
        assert not any("styles" in n or "formats" in n or "gl" in n.split(".") for n in named), (
            module,
            named,
        )


def test_an_image_is_checked_from_its_header_and_decoded_in_the_render_process():
    url = _url(_damaged_png())
    style = RenderParams.from_dict({"style": {"kind": "textured", "image": url}}).style
    assert style.image_file().size == (16, 16)  # read from IHDR, nothing decoded
    with pytest.raises(ParamsError) as e:
        styles.pattern_image(style.image_file())
    assert e.value.field == "style.image"
    assert e.value.message == "damaged or truncated PNG image"


def test_a_jpeg_size_is_read_from_its_frame_header():
    out = io.BytesIO()
    Image.fromarray(np.zeros((1025, 7, 3), np.uint8)).save(out, format="JPEG")
    with pytest.raises(LimitError) as e:
        RenderParams.from_dict(
            {"style": {"kind": "textured", "image": _url(out.getvalue(), "image/jpeg")}}
        )
    assert e.value.field == "style.image"
    assert "7×1025 pixels, over the limit of 1024×1024" in e.value.message


# --- a style's texture in the cost -----------------------------------------------------------


def test_a_matcap_texture_over_budget_is_refused_naming_style_size():
    limits = cost.RenderLimits()
    big = RenderParams.from_dict({"size": 512, "style": {"kind": "matcap", "size": 4096}})
    with pytest.raises(LimitError) as e:
        cost.check(big, limits)
    assert e.value.field == "style.size"
    assert "2.50 GiB" in e.value.message and "(max_work_bytes)" in e.value.message
    ok = cost.check(
        big.model_copy(update={"style": big.style.model_copy(update={"size": 2048})}), limits
    )
    assert ok.style_bytes == 2048 * 2048 * styles.MATCAP_BYTES_PER_TEXEL
    # a smaller budget (the setting) refuses that one too
    with pytest.raises(LimitError):
        cost.check(
            RenderParams.from_dict({"style": {"kind": "matcap", "size": 2048}}),
            cost.RenderLimits(max_work_bytes=256 * 2**20),
        )


def test_an_image_costs_its_pixels():
    url = _url(_png(np.zeros((64, 32), np.uint8)))
    c = cost.cost(RenderParams.from_dict({"style": {"kind": "textured", "image": url}}))
    assert c.style_bytes == 64 * 32 * styles.IMAGE_BYTES_PER_PIXEL
    assert cost.cost(RenderParams.from_dict({"style": "textured"})).style_bytes == 0


def test_over_http_a_big_matcap_is_413_naming_style_size_at_once(render_client):
    body = {"mesh": "sphere", "size": 512, "style": {"kind": "matcap", "size": 4096}}
    t = time.perf_counter()
    r = render_client.post("api/render", json=body)
    elapsed = time.perf_counter() - t
    assert r.status_code == 413, r.text
    assert r.json()["error"]["field"] == "style.size"
    assert "max_work_bytes" in r.json()["error"]["message"]
    assert elapsed < 1.0
    # within budget it renders
    small = body | {"size": 64, "style": {"kind": "matcap", "size": 256}, "antialias": "none"}
    assert render_client.post("api/render", json=small).status_code == 200


def test_over_http_a_damaged_image_is_422_naming_style_image(render_client):
    body = {"mesh": "sphere", "size": 32, "antialias": "none"}
    style = {"kind": "textured", "image": _url(_damaged_png())}
    r = render_client.post("api/render", json=body | {"style": style})
    assert r.status_code == 422, r.text
    assert r.json()["error"]["field"] == "style.image"
    assert r.json()["error"]["message"] == "damaged or truncated PNG image"
