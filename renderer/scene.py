"""What a render looks like, as plain data: camera, light, outlines, size, background, shading.

Pure numpy, no GL. ``RenderParams.from_dict`` validates the ``POST /api/render`` body (DESIGN.md
§5) and raises ``ShadeTableError`` subclasses whose ``field`` names the offending key
(``camera.fov``, ``outline.crease.angle``...). The camera maths (view and projection matrices,
auto-framing of the mesh's bounding sphere) lives here so that it can be tested without a GPU.

Conventions: right-handed, column vectors, OpenGL clip space (NDC z in [-1, 1]). View space
looks down -z with +y up and +x right. ``up="z"`` (CAD, STL) is handled by rotating world +z
onto the canonical +y before the orbit, so yaw and pitch mean the same thing for both.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from renderer.color import parse_hex, srgb_to_linear
from renderer.errors import LimitError, ShadeTableError, whole_number

MAX_SIZE = 4096
PROJECTIONS = ("perspective", "orthographic")
UP_AXES = ("auto", "y", "z")
# STL comes from CAD, where z is up; glTF, OBJ and the rest are y-up by convention.
Z_UP_FORMATS = frozenset({"stl"})
LIGHT_SPACES = ("view", "world")
SHADINGS = ("pixel", "vertex")
MAPPINGS = ("clamped", "half_lambert")
SILHOUETTE_METHODS = ("edges", "hull", "backface")
MSAA_SAMPLES = (1, 2, 4, 8, 16)
SUPERSAMPLE_FACTORS = (1, 2, 3, 4)
MAX_LINE_WIDTH = 64.0
# The bounding sphere fills the shorter side of the frame less this margin, so that silhouette
# lines a few pixels wide stay inside the picture.
FRAME_MARGIN = 1.06

DEFAULT_LIGHT = (0.5, 0.6, 0.62)


class ParamsError(ShadeTableError):
    """A render parameter that is malformed or out of range; ``field`` names it."""

    code = "invalid_params"


RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Camera:
    """Orbit camera around the mesh's bounding sphere. Angles in degrees."""

    yaw: float = 30.0
    pitch: float = 20.0
    zoom: float = 1.0
    fov: float = 35.0  # vertical field of view, perspective only
    projection: str = "perspective"
    up: str = "auto"  # "auto": z for formats in Z_UP_FORMATS, else y (see for_mesh)

    def for_mesh(self, mesh_format: str) -> "Camera":
        """This camera with ``up="auto"`` resolved for a mesh loaded from ``mesh_format``."""
        if self.up != "auto":
            return self
        return replace(self, up="z" if mesh_format.lower() in Z_UP_FORMATS else "y")

    def rotation(self) -> np.ndarray:
        """(3, 3) world -> view rotation (no translation); an unresolved "auto" is y."""
        basis = _UP_BASIS.get(self.up, _UP_BASIS["y"])
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        # Orbit: the camera sits at yaw about +y, raised by pitch, looking at the centre.
        ry = _rot_y(-yaw)
        rx = _rot_x(pitch)
        return rx @ ry @ basis

    def eye_direction(self) -> np.ndarray:
        """Unit vector, world space, from the target towards the camera."""
        return self.rotation().T @ np.array([0.0, 0.0, 1.0])

    def distance(self, radius: float, aspect: float, margin: float = FRAME_MARGIN) -> float:
        """Camera distance from the sphere centre that frames the sphere (zoom 1)."""
        radius = max(float(radius), 1e-12)
        if self.projection == "orthographic":
            return 3.0 * radius
        half = self._half_fov_min(aspect)
        # The sphere's outline subtends asin(r / d); choose it so that its tangent is the
        # frame's divided by the margin, which fills the frame alike at any field of view.
        cone = math.atan(math.tan(half) / margin)
        return radius / math.sin(cone)

    def _half_fov_min(self, aspect: float) -> float:
        half_y = math.radians(self.fov) / 2.0
        half_x = math.atan(math.tan(half_y) * aspect)
        return min(half_y, half_x)

    def view_matrix(self, center, radius: float, aspect: float,
                    margin: float = FRAME_MARGIN) -> np.ndarray:
        """(4, 4) float64 world -> view."""
        rot = self.rotation()
        d = self.distance(radius, aspect, margin)
        m = np.eye(4)
        m[:3, :3] = rot
        # The centre lands at (0, 0, -d) in view space.
        m[:3, 3] = -rot @ np.asarray(center, dtype=np.float64) + np.array([0.0, 0.0, -d])
        return m

    def projection_matrix(self, radius: float, aspect: float,
                          margin: float = FRAME_MARGIN) -> np.ndarray:
        """(4, 4) float64 view -> clip, with near and far planes hugging the sphere."""
        radius = max(float(radius), 1e-12)
        d = self.distance(radius, aspect, margin)
        # Slack beyond the sphere so that outlines pulled towards the camera are not clipped.
        near = max(d - radius * 1.1, d * 1e-3)
        far = d + radius * 1.1
        if self.projection == "orthographic":
            half_h = radius * margin / self.zoom
            if aspect < 1.0:
                half_h /= aspect
            half_w = half_h * aspect
            return _ortho(half_w, half_h, near, far)
        half_y = math.radians(self.fov) / 2.0
        # Zoom is a lens zoom: it narrows the field of view, so the camera never enters the
        # sphere and the perspective stays that of the framing distance.
        t = math.tan(half_y) / self.zoom
        return _perspective(t * aspect, t, near, far)


@dataclass(frozen=True)
class Light:
    """Directional light. ``direction`` points from the surface towards the light."""

    direction: tuple[float, float, float] = DEFAULT_LIGHT
    color: RGB = (1.0, 1.0, 1.0)  # sRGB-encoded
    space: str = "view"

    def view_direction(self, camera: Camera) -> np.ndarray:
        """Unit (3,) direction in view space."""
        d = np.asarray(self.direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        if self.space == "world":
            d = camera.rotation() @ d
        return d

    def linear_color(self) -> np.ndarray:
        return srgb_to_linear(np.asarray(self.color)).astype(np.float32)


@dataclass(frozen=True)
class Line:
    """One kind of outline: width in output pixels and an sRGB colour."""

    width: float = 1.0
    color: RGB = (0.0, 0.0, 0.0)

    def linear_color(self) -> np.ndarray:
        return srgb_to_linear(np.asarray(self.color)).astype(np.float32)


@dataclass(frozen=True)
class Outline:
    """Lines drawn over the shaded mesh. ``None`` means off."""

    silhouette: Line | None = Line(2.0)
    crease: Line | None = Line(1.0)
    material: Line | None = Line(1.0)
    boundary: Line | None = None
    crease_angle: float = 40.0  # degrees between face normals
    silhouette_method: str = "edges"


@dataclass(frozen=True)
class Specular:
    """A hard highlight band: where N·H ≥ threshold the colour is added."""

    color: RGB = (1.0, 1.0, 1.0)
    threshold: float = 0.95


@dataclass(frozen=True)
class Rim:
    """A hard rim band: where 1 − N·V ≥ 1 − width the colour is added."""

    color: RGB = (1.0, 1.0, 1.0)
    width: float = 0.25
    lit_only: bool = True  # only on the side facing the light


@dataclass(frozen=True)
class RenderParams:
    camera: Camera = field(default_factory=Camera)
    light: Light = field(default_factory=Light)
    outline: Outline = field(default_factory=Outline)
    size: tuple[int, int] = (512, 512)  # (width, height)
    background: tuple[float, float, float, float] | None = (1.0, 1.0, 1.0, 1.0)  # None: transparent
    shading: str = "pixel"
    mapping: str = "clamped"
    base_color: tuple[float, float, float, float] | None = None  # sRGB override
    msaa: int = 4
    supersample: int = 1
    soften: float = 0.0  # band-edge softening, output pixels
    specular: Specular | None = None
    rim: Rim | None = None

    @property
    def aspect(self) -> float:
        return self.size[0] / self.size[1]

    @classmethod
    def from_dict(cls, data: object, *, ignore: frozenset[str] | set[str] = frozenset()
                  ) -> "RenderParams":
        """Validate a render request's parameters. Keys in ``ignore`` (for instance ``mesh``,
        ``ramp``, ``format``, which the server handles) are skipped; any other unknown key is an
        error, so a typo never silently renders the default."""
        if data is None:
            return cls()
        d = _mapping(data, None)
        allowed = {"camera", "light", "outline", "size", "background", "shading", "mapping",
                   "base_color", "antialias", "soften", "specular", "rim"}
        _no_unknown(d, allowed | set(ignore), None)
        kw: dict = {}
        if "camera" in d:
            kw["camera"] = _camera(d["camera"])
        if "light" in d:
            kw["light"] = _light(d["light"])
        if "outline" in d:
            kw["outline"] = _outline(d["outline"])
        if "size" in d:
            kw["size"] = _size(d["size"])
        if "background" in d:
            kw["background"] = _background(d["background"])
        if "shading" in d:
            kw["shading"] = _choice(d["shading"], SHADINGS, "shading")
        if "mapping" in d:
            kw["mapping"] = _choice(d["mapping"], MAPPINGS, "mapping")
        if d.get("base_color") is not None:
            kw["base_color"] = _color(d["base_color"], "base_color")
        if "antialias" in d:
            kw["msaa"], kw["supersample"] = _antialias(d["antialias"])
        if "soften" in d:
            kw["soften"] = _number(d["soften"], "soften", 0.0, 16.0)
        if d.get("specular") is not None:
            kw["specular"] = _specular(d["specular"])
        if d.get("rim") is not None:
            kw["rim"] = _rim(d["rim"])
        params = cls(**kw)
        w, h = params.size
        if w * params.supersample > 8192 or h * params.supersample > 8192:
            raise LimitError(f"size × supersample must stay within 8192 pixels a side, got "
                             f"{w}×{h} × {params.supersample}", "antialias.supersample")
        return params

    def to_dict(self) -> dict:
        """The canonical request form (round-trips through ``from_dict``)."""
        from renderer.color import format_hex

        def line(ln: Line | None, **extra):
            if ln is None:
                return None
            return {"width": ln.width, "color": format_hex(ln.color), **extra}

        o = self.outline
        return {
            "camera": {"yaw": self.camera.yaw, "pitch": self.camera.pitch,
                       "zoom": self.camera.zoom, "fov": self.camera.fov,
                       "projection": self.camera.projection, "up": self.camera.up},
            "light": {"direction": list(self.light.direction),
                      "color": format_hex(self.light.color), "space": self.light.space},
            "outline": {
                "silhouette": line(o.silhouette, method=o.silhouette_method),
                "crease": line(o.crease, angle=o.crease_angle),
                "material": line(o.material),
                "boundary": line(o.boundary),
            },
            "size": list(self.size),
            "background": "transparent" if self.background is None
            else format_hex(self.background),
            "shading": self.shading,
            "mapping": self.mapping,
            "base_color": None if self.base_color is None else format_hex(self.base_color),
            "antialias": {"msaa": self.msaa, "supersample": self.supersample},
            "soften": self.soften,
            "specular": None if self.specular is None else {
                "color": format_hex(self.specular.color), "threshold": self.specular.threshold},
            "rim": None if self.rim is None else {
                "color": format_hex(self.rim.color), "width": self.rim.width,
                "lit_only": self.rim.lit_only},
        }


@dataclass(frozen=True)
class Frame:
    """The matrices of one render: everything the GL side needs from the camera and light."""

    view: np.ndarray  # (4, 4) float32 world -> view
    projection: np.ndarray  # (4, 4) float32 view -> clip
    light_dir: np.ndarray  # (3,) float32, view space, unit
    orthographic: bool
    radius: float
    distance: float


def frame(params: RenderParams, center, radius: float) -> Frame:
    """Camera and light matrices framing a bounding sphere for ``params``."""
    aspect = params.aspect
    cam = params.camera
    radius = float(radius) if radius > 0 and math.isfinite(radius) else 1.0
    margin = frame_margin(params)
    view = cam.view_matrix(center, radius, aspect, margin)
    proj = cam.projection_matrix(radius, aspect, margin)
    return Frame(view.astype(np.float32), proj.astype(np.float32),
                 params.light.view_direction(cam).astype(np.float32),
                 cam.projection == "orthographic", radius, cam.distance(radius, aspect, margin))


def frame_margin(params: RenderParams) -> float:
    """FRAME_MARGIN, or more where the silhouette (drawn outside the outline) would not fit:
    the sphere's radius in pixels plus the line width stays inside the shorter side."""
    half = min(params.size) / 2.0
    line = params.outline.silhouette
    pad = (line.width if line is not None else 0.0) + 1.0
    if half - pad <= half / 4:
        return max(FRAME_MARGIN, 4.0)
    return max(FRAME_MARGIN, half / (half - pad))


def project(frame_: Frame, points, size) -> np.ndarray:
    """World points (n, 3) -> pixel coordinates (n, 2), x right, y down, top-left origin,
    pixel centres at half integers. For tests and overlays."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    clip = np.c_[p, np.ones(len(p))] @ (frame_.projection.astype(np.float64)
                                         @ frame_.view.astype(np.float64)).T
    ndc = clip[:, :3] / clip[:, 3:4]
    w, h = size
    return np.c_[(ndc[:, 0] + 1) * 0.5 * w, (1 - ndc[:, 1]) * 0.5 * h]


# --- matrices -------------------------------------------------------------------------------

_UP_BASIS = {
    "y": np.eye(3),
    # world (x, y, z) with z up -> canonical (x, z, -y): a front view looks along +y.
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _perspective(tx: float, ty: float, near: float, far: float) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 0] = 1.0 / tx
    m[1, 1] = 1.0 / ty
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def _ortho(half_w: float, half_h: float, near: float, far: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = 1.0 / half_w
    m[1, 1] = 1.0 / half_h
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


# --- validation -----------------------------------------------------------------------------

def _join(prefix: str | None, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _mapping(value: object, fld: str | None) -> Mapping:
    if not isinstance(value, Mapping):
        raise ParamsError("must be an object", fld)
    return value


def _no_unknown(d: Mapping, allowed: set[str], prefix: str | None) -> None:
    unknown = sorted(str(k) for k in set(d) - allowed)
    if unknown:
        raise ParamsError(f"unknown key {unknown[0]!r}; expected one of "
                          f"{', '.join(sorted(allowed))}", _join(prefix, unknown[0]))


def _number(value: object, fld: str, lo: float, hi: float, *, lo_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamsError(f"must be a number, got {value!r:.40}", fld)
    try:
        v = float(value)
    except OverflowError:  # an integer past the float range
        v = math.inf
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v <= lo):
        bound = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
        raise ParamsError(f"must be in {bound}, got {v!r}", fld)
    return v


def _choice(value: object, choices: tuple[str, ...], fld: str) -> str:
    if value not in choices:
        raise ParamsError(f"must be one of {', '.join(choices)}, got {value!r:.40}", fld)
    return value  # type: ignore[return-value]


def _color(value: object, fld: str) -> tuple[float, float, float, float]:
    try:
        return parse_hex(value, fld)
    except ShadeTableError as e:
        raise ParamsError(e.message, fld) from None


def _rgb(value: object, fld: str) -> RGB:
    return _color(value, fld)[:3]


def _camera(value: object) -> Camera:
    d = _mapping(value, "camera")
    _no_unknown(d, {"yaw", "pitch", "zoom", "fov", "projection", "up"}, "camera")
    cam = Camera()
    kw = {}
    if "yaw" in d:
        kw["yaw"] = _number(d["yaw"], "camera.yaw", -3600.0, 3600.0)
    if "pitch" in d:
        kw["pitch"] = _number(d["pitch"], "camera.pitch", -90.0, 90.0)
    if "zoom" in d:
        kw["zoom"] = _number(d["zoom"], "camera.zoom", 0.05, 50.0)
    if "fov" in d:
        kw["fov"] = _number(d["fov"], "camera.fov", 1.0, 150.0)
    if "projection" in d:
        kw["projection"] = _choice(d["projection"], PROJECTIONS, "camera.projection")
    if "up" in d:
        kw["up"] = _choice(d["up"], UP_AXES, "camera.up")
    return replace(cam, **kw)


def _light(value: object) -> Light:
    d = _mapping(value, "light")
    _no_unknown(d, {"direction", "azimuth", "elevation", "color", "space"}, "light")
    kw = {}
    if "direction" in d and ("azimuth" in d or "elevation" in d):
        raise ParamsError("give either direction or azimuth/elevation, not both",
                          "light.direction")
    if "direction" in d:
        v = d["direction"]
        if not isinstance(v, list | tuple) or len(v) != 3:
            raise ParamsError("must be [x, y, z]", "light.direction")
        vec = tuple(_number(c, f"light.direction[{i}]", -1e6, 1e6) for i, c in enumerate(v))
        if math.hypot(*vec) < 1e-9:
            raise ParamsError("must not be the zero vector", "light.direction")
        kw["direction"] = vec
    elif "azimuth" in d or "elevation" in d:
        az = math.radians(_number(d.get("azimuth", 0.0), "light.azimuth", -3600.0, 3600.0))
        el = math.radians(_number(d.get("elevation", 0.0), "light.elevation", -90.0, 90.0))
        # Azimuth 0 points at the viewer (view space) or along +z (world, y up); positive
        # azimuth turns towards +x; elevation lifts towards +y.
        kw["direction"] = (math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))
    if "color" in d:
        kw["color"] = _rgb(d["color"], "light.color")
    if "space" in d:
        kw["space"] = _choice(d["space"], LIGHT_SPACES, "light.space")
    return replace(Light(), **kw)


def _line(value: object, fld: str, default: Line | None, extra: tuple[str, ...] = ()
          ) -> tuple[Line | None, Mapping]:
    if value is None or value is False:
        return None, {}
    if value is True:
        return default or Line(), {}
    d = _mapping(value, fld)
    _no_unknown(d, {"width", "color", *extra}, fld)
    base = default or Line()
    width = _number(d.get("width", base.width), f"{fld}.width", 0.0, MAX_LINE_WIDTH)
    color = _rgb(d["color"], f"{fld}.color") if "color" in d else base.color
    return (Line(width, color) if width > 0 else None), d


def _outline(value: object) -> Outline:
    if value is None or value is False:
        return Outline(None, None, None, None)
    d = _mapping(value, "outline")
    _no_unknown(d, {"silhouette", "crease", "material", "boundary"}, "outline")
    o = Outline()
    kw = {}
    if "silhouette" in d:
        kw["silhouette"], sd = _line(d["silhouette"], "outline.silhouette", o.silhouette,
                                     ("method",))
        if "method" in sd:
            kw["silhouette_method"] = _choice(sd["method"], SILHOUETTE_METHODS,
                                              "outline.silhouette.method")
    if "crease" in d:
        kw["crease"], cd = _line(d["crease"], "outline.crease", o.crease, ("angle",))
        if "angle" in cd:
            kw["crease_angle"] = _number(cd["angle"], "outline.crease.angle", 0.0, 180.0)
    if "material" in d:
        kw["material"], _ = _line(d["material"], "outline.material", o.material)
    if "boundary" in d:
        kw["boundary"], _ = _line(d["boundary"], "outline.boundary", Line(1.0))
    return replace(o, **kw)


def _size(value: object) -> tuple[int, int]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value, value]
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ParamsError("must be [width, height]", "size")
    width, height = (whole_number(v, "size", 1, MAX_SIZE, ParamsError, " pixels") for v in value)
    return width, height


def _background(value: object) -> tuple[float, float, float, float] | None:
    if value is None or value == "transparent":
        return None
    return _color(value, "background")


def _antialias(value: object) -> tuple[int, int]:
    """``4`` (MSAA samples), ``"none"``, or ``{"msaa": n, "supersample": k}``."""
    if value is None or value == "none" or value is False:
        return 1, 1
    if isinstance(value, int) and not isinstance(value, bool):
        value = {"msaa": value}
    d = _mapping(value, "antialias")
    _no_unknown(d, {"msaa", "supersample"}, "antialias")
    msaa = d.get("msaa", 4 if "supersample" not in d else 1)
    ss = d.get("supersample", 1)
    if msaa not in MSAA_SAMPLES or isinstance(msaa, bool):
        raise ParamsError(f"must be one of {MSAA_SAMPLES}, got {msaa!r:.40}", "antialias.msaa")
    if ss not in SUPERSAMPLE_FACTORS or isinstance(ss, bool):
        raise ParamsError(f"must be one of {SUPERSAMPLE_FACTORS}, got {ss!r:.40}",
                          "antialias.supersample")
    return int(msaa), int(ss)


def _specular(value: object) -> Specular:
    if value is True:
        return Specular()
    d = _mapping(value, "specular")
    _no_unknown(d, {"color", "threshold"}, "specular")
    s = Specular()
    return Specular(
        _rgb(d["color"], "specular.color") if "color" in d else s.color,
        _number(d.get("threshold", s.threshold), "specular.threshold", 0.0, 1.0),
    )


def _rim(value: object) -> Rim:
    if value is True:
        return Rim()
    d = _mapping(value, "rim")
    _no_unknown(d, {"color", "width", "lit_only"}, "rim")
    r = Rim()
    lit_only = d.get("lit_only", r.lit_only)
    if not isinstance(lit_only, bool):
        raise ParamsError("must be true or false", "rim.lit_only")
    return Rim(
        _rgb(d["color"], "rim.color") if "color" in d else r.color,
        _number(d.get("width", r.width), "rim.width", 0.0, 1.0),
        lit_only,
    )
