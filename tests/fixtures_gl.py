"""GL fixtures (owned by the renderer work).

``gl_ctx``: one headless EGL context for the whole session (skipped locally, a failure in CI
when EGL is missing), made current for each test that uses it. ``renderer``: the session's
``CelRenderer``; after each test that uses it the context must report ``GL_NO_ERROR``.
``render``: ``render(mesh, ramp_or_table, **params)`` -> RenderResult, params as the
``POST /api/render`` body.
"""

import numpy as np
import pytest

from tests.conftest import skip_or_fail


@pytest.fixture(scope="session")
def gl_ctx():
    try:
        from renderer.gl.context import create_context

        ctx = create_context()
    except Exception as e:  # no EGL, no libGL, no moderngl: all mean "no GL here"
        skip_or_fail(f"headless EGL OpenGL is unavailable: {e}")
    yield ctx
    ctx.release()


def _make_current(ctx) -> None:
    """Make ``ctx`` the thread's current context and leave it so. A command run in this
    process (the CLI's render, ``renderer.batch``) makes and releases a context of its own,
    which leaves none current: the next GL test then failed with GL_INVALID_VALUE, or not,
    depending on the order the files ran in. (Not ``with ctx``: its exit would make current
    again whatever was before, which may be that released context.)"""
    ctx.__enter__()


@pytest.fixture(autouse=True)
def _gl_ctx_current(request):
    """The session's context, current for every test that uses it."""
    if "gl_ctx" in request.fixturenames:
        _make_current(request.getfixturevalue("gl_ctx"))


@pytest.fixture(scope="session")
def _session_renderer(gl_ctx):
    from renderer.gl.pipeline import CelRenderer

    # session fixtures are made before any test's own: this one must not meet another's context
    _make_current(gl_ctx)
    r = CelRenderer(gl_ctx)
    yield r
    r.release()


@pytest.fixture
def renderer(_session_renderer, gl_ctx):
    assert gl_ctx.error == "GL_NO_ERROR"
    yield _session_renderer
    assert gl_ctx.error == "GL_NO_ERROR"


@pytest.fixture
def render(renderer):
    from renderer.ramp.model import Ramp
    from renderer.render.params import RenderParams

    def _render(mesh, ramp, key=None, **params):
        table = ramp.sample() if isinstance(ramp, Ramp) else np.asarray(ramp, np.float32)
        return renderer.render(mesh, key, table, RenderParams.from_dict(params))

    return _render
