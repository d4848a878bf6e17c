"""renderer.render.compose: encoding, contact sheets and animations (PIL, no GL)."""

import io

import numpy as np
import pytest
from PIL import Image

from renderer.errors import UnsupportedFormatError
from renderer.render import compose


def _image(color, size=(24, 32), alpha=255):
    a = np.zeros((size[1], size[0], 4), np.uint8)
    a[..., :3] = color
    a[..., 3] = alpha
    return a


@pytest.mark.parametrize("fmt", ["png", "webp", "jpeg"])
def test_encode_round_trip(fmt):
    img = _image((200, 40, 10))
    data = compose.encode(img, fmt)
    back = np.asarray(Image.open(io.BytesIO(data)).convert("RGBA"))
    assert back.shape == img.shape
    tol = 3 if fmt == "jpeg" else 0  # png and (lossless) webp keep band edges exact
    assert np.abs(back.astype(int) - img).max() <= tol


def test_jpeg_flattens_alpha_over_white():
    data = compose.encode(_image((0, 0, 0), alpha=0), "jpeg")
    assert np.asarray(Image.open(io.BytesIO(data)))[5, 5].min() >= 250


def test_unknown_format():
    with pytest.raises(UnsupportedFormatError) as info:
        compose.encode(_image((0, 0, 0)), "bmp")
    assert info.value.field == "format"
    assert compose.image_format("JPG") == "jpeg"


def test_contact_sheet_layout():
    red, blue = _image((255, 0, 0)), _image((0, 0, 255))
    sheet = compose.contact_sheet([[red, blue], [blue, red]], ["warm", "cool"], ["front", "side"])
    h, w = sheet.shape[:2]
    assert h == compose.LABEL_HEIGHT + 2 * 32 + 3 * compose.GAP
    assert w > 2 * 24 + 3 * compose.GAP  # the label column
    left = w - (2 * 24 + 3 * compose.GAP)
    y0, x0 = compose.LABEL_HEIGHT + compose.GAP, left + compose.GAP
    assert tuple(sheet[y0 + 5, x0 + 5, :3]) == (255, 0, 0)
    assert tuple(sheet[y0 + 5, x0 + 24 + compose.GAP + 5, :3]) == (0, 0, 255)
    # The labels are drawn: some dark pixels in the label column and the top strip.
    assert sheet[y0 : y0 + 32, :left, :3].min() < 128
    assert sheet[: compose.LABEL_HEIGHT, left:, :3].min() < 128


def test_contact_sheet_without_labels():
    sheet = compose.contact_sheet([[_image((1, 2, 3))]])
    assert sheet.shape == (32 + 2 * compose.GAP, 24 + 2 * compose.GAP, 4)


@pytest.mark.parametrize("fmt", ["webp", "gif"])
def test_animation(fmt):
    frames = [_image((i * 60, 0, 0)) for i in range(4)]
    frames[1][:5, :, 3] = 0
    data = compose.animate(frames, fmt, fps=10)
    im = Image.open(io.BytesIO(data))
    assert im.format == fmt.upper() and im.n_frames == 4
    im.seek(2)
    assert abs(np.asarray(im.convert("RGBA"))[20, 10, 0] - 120) <= 4


@pytest.mark.parametrize("shape", [(512, 512, 4), (7, 3, 4), (5, 9, 3), (1, 1, 4)])
def test_png_decodes_exactly_with_pillow_and_libpng(shape):
    """The PNG container is written here (zlib-ng compresses): both decoders read it back
    bit for bit, with the colour type the image has (RGBA or RGB)."""
    import imagecodecs

    a = np.random.default_rng(7).integers(0, 256, shape, dtype=np.uint8)
    data = compose.encode(a, "png")
    with Image.open(io.BytesIO(data)) as im:
        assert im.mode == ("RGBA" if shape[2] == 4 else "RGB")
        np.testing.assert_array_equal(np.asarray(im), a)
    np.testing.assert_array_equal(imagecodecs.png_decode(data), a)
