"""Running Debian's Blender headless for the tests of the ``blender`` export and target: where
it is, how it is started, the ramps both test files export, and the export step itself."""

import os
import shutil
from pathlib import Path

from tests.conftest import skip_or_fail

BLENDER = os.environ.get("SHADE_TABLE_BLENDER", shutil.which("blender") or "/usr/bin/blender")

#: constant, linear (a hard step inside) and smooth in linear light: what Blender's ColorRamp
#: has a mode for each
RAMPS = {
    "constant": {
        "interpolation": "constant",
        "color_space": "srgb",
        "width": 32,
        "stops": [
            {"position": 0.0, "color": "#33264d"},
            {"position": 0.3, "color": "#8066a0"},
            {"position": 0.62, "color": "#e0c0a0"},
            {"position": 0.9, "color": "#ffffff"},
        ],
    },
    "linear": {
        "interpolation": "linear",
        "color_space": "srgb",
        "width": 48,
        "stops": [
            {"position": 0.1, "color": "#102040"},
            {"position": 0.5, "color": "#c04020"},
            {"position": 0.5, "color": "#f0a030"},
            {"position": 0.85, "color": "#fffff0"},
        ],
    },
    "smooth": {
        "interpolation": "smooth",
        "color_space": "linear",
        "width": 64,
        "stops": [
            {"position": 0.0, "color": "#000000"},
            {"position": 0.4, "color": "#4080c0"},
            {"position": 1.0, "color": "#ffffff"},
        ],
    },
}


def named(prefix: str, ramps: dict) -> dict:
    """The ramps, each named "<prefix> <kind>" (Blender finds its material by that name)."""
    return {kind: {"name": f"{prefix} {kind}", **ramp} for kind, ramp in ramps.items()}


def require_blender() -> None:
    if not (os.path.isfile(BLENDER) and os.access(BLENDER, os.X_OK)):
        skip_or_fail(f"Blender not found at {BLENDER} (apt-get install blender)")


def blender_command(*args: str) -> list[str]:
    """Blender headless; under xvfb-run where it is installed (EEVEE needs a GL context, which
    Debian's Blender also finds without a display)."""
    command = [BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", *args]
    xvfb = shutil.which("xvfb-run")
    return [xvfb, "-a", *command] if xvfb else command


def export_scripts(client, ramps: dict, folder: Path) -> list[str]:
    """Each ramp exported as a Blender script into ``folder``: Blender's ``--python`` args."""
    args = []
    for kind, ramp in ramps.items():
        r = client.post("api/ramps/export?format=blender", json=ramp)
        assert r.status_code == 200, r.text
        (folder / f"{kind}.py").write_bytes(r.content)
        args += ["--python", str(folder / f"{kind}.py")]
    return args
