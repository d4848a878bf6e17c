"""Built-in ramps: Lander's tables, banded toon ramps, a highlight band, Gooch and a smooth
Gouraud baseline. ``PRESETS`` maps a stable kebab-case id to a ``Ramp`` (whose ``name`` is for
people); ``DESCRIPTIONS`` says what each is for; ``describe()`` gives both for the API and CLI.
"""

from renderer.errors import RampError
from renderer.ramp.color import parse_hex
from renderer.ramp.model import DEFAULT_WIDTH, Ramp, Stop

MAX_BANDS = 16


def _scaled(color: str, level: float, field: str) -> tuple[float, float, float, float]:
    """The colour's encoded RGB times ``level`` (alpha kept), as Lander scaled the material."""
    r, g, b, a = parse_hex(color, field)
    return (r * level, g * level, b * level, a)


def _level(value: object, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value <= 1:
        raise RampError(f"must be a number in [0, 1], got {value!r:.40}", field)
    return float(value)


def lander_table(
    shadow_color: str = "#ffffff",
    shadow_level: float = 0.4,
    lit_color: str = "#ffffff",
    lit_level: float = 1.0,
    threshold: float = 0.375,
    bands: int = 2,
    highlight_level: float | None = None,
    highlight_threshold: float = 0.9,
    highlight_color: str = "#ffffff",
    width: int = DEFAULT_WIDTH,
    name: str | None = None,
) -> Ramp:
    """A constant (banded) shade table in Lander's manner.

    Colours are sRGB hex; each band's colour is its colour scaled by its level, in encoded
    values, as his tables scaled the material colour (level 0.4 on white -> 0.4 grey).

    - Below ``threshold`` (u = max(N·L, 0)): the shadow band, ``shadow_color × shadow_level``.
    - ``bands`` = 2: one lit band, ``lit_color × lit_level``, from ``threshold`` on.
    - ``bands`` = n > 2: n − 1 lit bands splitting [threshold, end) evenly, where end is
      ``highlight_threshold`` with a highlight and 1 without. Band k (0 = shadow, n − 1 =
      brightest) has level shadow + (lit − shadow)·k/(n − 1) and colour mixed from shadow to
      lit colour by the same fraction.
    - ``highlight_level`` not None: a last band from ``highlight_threshold`` on,
      ``highlight_color × highlight_level``.

    Bad arguments raise RampError naming the argument.
    """
    shadow_level = _level(shadow_level, "shadow_level")
    lit_level = _level(lit_level, "lit_level")
    threshold = _level(threshold, "threshold")
    if isinstance(bands, bool) or not isinstance(bands, int) or not 2 <= bands <= MAX_BANDS:
        raise RampError(f"must be a whole number from 2 to {MAX_BANDS}, got {bands!r:.40}", "bands")
    end = 1.0
    if highlight_level is not None:
        highlight_level = _level(highlight_level, "highlight_level")
        highlight_threshold = _level(highlight_threshold, "highlight_threshold")
        if highlight_threshold <= threshold:
            raise RampError("must be above threshold", "highlight_threshold")
        end = highlight_threshold
    if not 0 < threshold < 1:
        raise RampError("must be strictly between 0 and 1", "threshold")

    shadow = parse_hex(shadow_color, "shadow_color")
    lit = parse_hex(lit_color, "lit_color")
    stops = []
    for k in range(bands):
        f = k / (bands - 1)
        level = shadow_level + (lit_level - shadow_level) * f
        r, g, b = (
            min(1.0, (s + (t - s) * f) * level) for s, t in zip(shadow[:3], lit[:3], strict=True)
        )
        alpha = shadow[3] + (lit[3] - shadow[3]) * f
        position = 0.0 if k == 0 else threshold + (end - threshold) * (k - 1) / (bands - 1)
        stops.append(Stop(position, (r, g, b, alpha)))
    if highlight_level is not None:
        stops.append(
            Stop(highlight_threshold, _scaled(highlight_color, highlight_level, "highlight_color"))
        )
    if name is None:
        name = f"Lander {bands}-band" + (" + highlight" if highlight_level is not None else "")
    return Ramp.create(stops, "constant", width=width, name=name)


def _hex_ramp(
    name: str,
    stops: list[tuple[float, str]],
    interpolation: str = "constant",
    color_space: str = "srgb",
) -> Ramp:
    return Ramp.create(
        [Stop(p, parse_hex(c)) for p, c in stops], interpolation, color_space, DEFAULT_WIDTH, name
    )


_PRESETS: list[tuple[str, Ramp, str]] = [
    (
        "lander-two-tone",
        _hex_ramp("Lander two-tone", [(0.0, "#66667f"), (0.375, "#ffffff")]),
        "Two bands, the edge at N·L = 0.375 (ε in the article): texels 0–11 dark, 12–31 lit.",
    ),
    (
        "lander-default",
        lander_table(
            shadow_level=0.4,
            lit_level=0.9,
            threshold=8 / 32,
            highlight_level=1.0,
            highlight_threshold=29 / 32,
            name="Lander default.shd",
        ),
        "Lander's sample default.shd: 0.4 ×8, 0.9 ×21, 1.0 ×3, a shadow, a lit band and a "
        "narrow highlight.",
    ),
    (
        "lander-oneshad",
        lander_table(shadow_level=0.4, lit_level=1.0, threshold=14 / 32, name="Lander oneshad.shd"),
        "Lander's sample oneshad.shd: 0.4 ×14 then 1.0 ×18, one hard shadow.",
    ),
    (
        "three-band",
        lander_table(shadow_level=0.35, lit_level=1.0, threshold=0.3, bands=3, name="Three bands"),
        "Shadow, mid tone and light: levels 0.35, 0.675, 1.0, edges at 0.3 and 0.65.",
    ),
    (
        "four-band",
        lander_table(shadow_level=0.3, lit_level=1.0, threshold=0.25, bands=4, name="Four bands"),
        "Four even steps of light from 0.3 to 1.0 above N·L = 0.25.",
    ),
    (
        "highlight",
        lander_table(
            shadow_level=0.45,
            lit_level=0.8,
            threshold=0.35,
            highlight_level=1.0,
            highlight_threshold=0.92,
            name="Two-tone + highlight",
        ),
        "Shadow, body colour at 0.8 and a white highlight band above N·L = 0.92.",
    ),
    (
        "warm-shadow",
        _hex_ramp("Warm lit, cool shadow", [(0.0, "#5b4e8c"), (0.4, "#fff4e0")]),
        "Two tones with a violet shadow and a warm light, the anime-cel look.",
    ),
    (
        "soft-two-tone",
        _hex_ramp(
            "Soft two-tone",
            [(0.0, "#66667f"), (0.33, "#66667f"), (0.42, "#ffffff")],
            "smooth",
            "linear",
        ),
        "Lander two-tone with a smoothstep edge a tenth wide instead of a hard one.",
    ),
    (
        "eight-step",
        lander_table(shadow_level=0.2, lit_level=1.0, threshold=0.125, bands=8, name="Eight steps"),
        "Posterised lighting: eight even bands, for a printed or pixel-art look.",
    ),
    (
        "gooch",
        _hex_ramp("Gooch warm/cool", [(0.0, "#4040cc"), (1.0, "#cccc40")], "linear", "oklab"),
        "Gooch et al.'s technical-illustration shading: cool blue in shadow to warm yellow in "
        "light, blended in Oklab so the middle stays bright.",
    ),
    (
        "gouraud",
        _hex_ramp("Gouraud (smooth)", [(0.0, "#000000"), (1.0, "#ffffff")], "linear", "linear"),
        "The smooth baseline of the article's Figure 2: black to white, linear in light, i.e. "
        "plain Lambert N·L.",
    ),
]

PRESETS: dict[str, Ramp] = {key: ramp for key, ramp, _ in _PRESETS}
DESCRIPTIONS: dict[str, str] = {key: text for key, _, text in _PRESETS}


def get_preset(name: object) -> Ramp:
    """The preset with this id; RampError naming it and listing the ids otherwise."""
    if not isinstance(name, str) or name not in PRESETS:
        raise RampError(f"no preset {name!r:.40}; choose one of {', '.join(PRESETS)}", "preset")
    return PRESETS[name]


def describe() -> list[dict]:
    """Every preset as ``{"id", "name", "description", "ramp"}`` (the ramp as its document)."""
    return [
        {
            "id": key,
            "name": PRESETS[key].name,
            "description": DESCRIPTIONS[key],
            "ramp": PRESETS[key].to_dict(),
        }
        for key in PRESETS
    ]
