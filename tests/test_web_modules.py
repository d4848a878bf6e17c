"""The editor's pure ES modules (web/color.js, ramp-math.js, store.js, schedule.js,
render-request.js, api.js helpers), run in real Chromium through page.evaluate: no Node
toolchain needed. The sampler is checked against renderer.ramp, the Python reference."""

import numpy as np
import pytest

from renderer.ramp.model import Ramp

pytestmark = pytest.mark.browser

MODULES = ["color", "ramp-math", "store", "schedule", "render-request", "api"]


@pytest.fixture(scope="module")
def js(chromium, static_web):
    """``js(body, arg)``: run an async function body with ``M`` (the modules) and ``arg``."""
    page = chromium.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(static_web + "__blank__.html")
    page.evaluate(
        """async (names) => {
            window.M = {};
            for (const n of names) {
              const key = n.replace(/-(\\w)/g, (_, c) => c.toUpperCase());
              window.M[key] = await import(new URL(`./${n}.js`, location.href).href);
            }
        }""",
        MODULES,
    )

    def run(body, arg=None):
        return page.evaluate(f"async (arg) => {{ const M = window.M; {body} }}", arg)

    yield run
    assert not errors, errors
    page.close()


# ------------------------------------------------------------------ color.js


def test_parse_hex_accepts_the_document_spellings(js):
    out = js("""return ["#66667f", "#66667F80", "fff", "#abcd", "  #000000 "]
                .map((t) => M.color.parseHex(t));""")
    assert out[0] == pytest.approx({"r": 0x66 / 255, "g": 0x66 / 255, "b": 0x7F / 255, "a": 1})
    assert out[1]["a"] == pytest.approx(0x80 / 255)
    assert out[2] == {"r": 1, "g": 1, "b": 1, "a": 1}
    assert out[3] == pytest.approx(
        {"r": 0xAA / 255, "g": 0xBB / 255, "b": 0xCC / 255, "a": 0xDD / 255}
    )
    assert out[4] == {"r": 0, "g": 0, "b": 0, "a": 1}


def test_parse_hex_rejects_garbage(js):
    out = js("""return ["#12zz45", "", "#12345", "#1234567", "red", null, 42, "##fff"]
                .map((t) => M.color.parseHex(t));""")
    assert out == [None] * 8


def test_format_hex_round_trips_and_drops_opaque_alpha(js):
    out = js("""const {parseHex, formatHex, normalizeHex} = M.color;
                return [formatHex(parseHex("#66667F")), formatHex(parseHex("#10203040")),
                        formatHex({r: 1, g: 0, b: 0}, true), normalizeHex("#ABC"),
                        normalizeHex("nope"), formatHex({r: 1.2, g: -1, b: 0.5})];""")
    assert out == ["#66667f", "#10203040", "#ff0000ff", "#aabbcc", None, "#ff0080"]


def test_transfer_functions_and_oklab_match_the_reference(js):
    from renderer.ramp.color import linear_to_oklab, srgb_to_linear

    xs = [0.0, 0.02, 0.04045, 0.2, 0.5, 0.8, 1.0]
    out = js(
        """const c = M.color;
                return {lin: arg.map(c.srgbToLinear),
                        back: arg.map((x) => c.linearToSrgb(c.srgbToLinear(x))),
                        lab: c.linearToOklab([0.2, 0.5, 0.7]),
                        rgb: c.oklabToLinear(c.linearToOklab([0.2, 0.5, 0.7]))};""",
        xs,
    )
    assert out["lin"] == pytest.approx(srgb_to_linear(np.array(xs)).tolist(), abs=1e-12)
    assert out["back"] == pytest.approx(xs, abs=1e-7)  # the two pieces meet within 3e-8
    assert out["lab"] == pytest.approx(
        linear_to_oklab(np.array([[0.2, 0.5, 0.7]]))[0].tolist(), abs=1e-9
    )
    assert out["rgb"] == pytest.approx([0.2, 0.5, 0.7], abs=1e-6)  # 10-digit matrices


def test_hsv_round_trip(js):
    out = js("""const c = M.color;
                return ["#ff0000", "#00ff80", "#123456", "#808080", "#000000"].map((h) => {
                  const hsv = c.rgbToHsv(c.parseHex(h));
                  return [hsv, c.formatHex(c.hsvToRgb(hsv))];
                });""")
    assert [hex_ for _, hex_ in out] == ["#ff0000", "#00ff80", "#123456", "#808080", "#000000"]
    assert out[0][0] == {"h": 0, "s": 1, "v": 1}
    assert out[3][0]["s"] == 0


# ------------------------------------------------------------------ ramp-math.js


def test_sort_is_stable_and_insert_goes_after_equal_positions(js):
    out = js("""const R = M.rampMath;
                const stops = [{id: "a", position: 0.5, color: "#111111"},
                               {id: "b", position: 0.1, color: "#222222"},
                               {id: "c", position: 0.5, color: "#333333"}];
                const sorted = R.sortStops(stops).map((s) => s.id);
                const ins = R.insertStop(R.sortStops(stops), 0.5, "#FF0000");
                return {sorted, after: ins.stops.map((s) => s.color), newId: ins.id,
                        at: ins.stops.findIndex((s) => s.id === ins.id)};""")
    assert out["sorted"] == ["b", "a", "c"]
    assert out["after"] == ["#222222", "#111111", "#333333", "#ff0000"]
    assert out["at"] == 3


def test_remove_keeps_the_last_stop_and_selects_a_neighbour(js):
    out = js("""const R = M.rampMath;
                const stops = [{id: "a", position: 0, color: "#000000"},
                               {id: "b", position: 0.5, color: "#ffffff"},
                               {id: "c", position: 1, color: "#ff0000"}];
                const r1 = R.removeStop(stops, "c");
                const r2 = R.removeStop(stops, "a");
                const one = [{id: "z", position: 0.3, color: "#000000"}];
                const r3 = R.removeStop(one, "z");
                return [r1.stops.length, r1.id, r2.id, r3.stops.length, r3.stops === one];""")
    assert out == [2, "b", "b", 1, True]


def test_move_clamps_and_resorts(js):
    out = js("""const R = M.rampMath;
                const stops = [{id: "a", position: 0.2, color: "#000000"},
                               {id: "b", position: 0.6, color: "#ffffff"}];
                return [R.moveStop(stops, "a", 0.9).map((s) => [s.id, s.position]),
                        R.moveStop(stops, "b", -3)[0].position,
                        R.moveStop(stops, "b", 7)[1].position,
                        R.clampPosition(NaN), R.clampPosition(0.1 + 0.2)];""")
    assert out[0] == [["b", 0.6], ["a", 0.9]]
    assert out[1] == 0 and out[2] == 1
    assert out[3] == 0 and out[4] == 0.3


def test_key_steps_are_a_texel_or_a_hundredth_and_shift_is_ten_of_them(js):
    out = js("""const f = M.rampMath.positionForKey;
                return [f("ArrowRight", 0.375, 32), f("ArrowLeft", 0.375, 32),
                        f("ArrowRight", 0.5, 1024), f("ArrowRight", 0.5, 32, true),
                        f("ArrowUp", 0.95, 32, true), f("Home", 0.5, 32), f("End", 0.5, 32),
                        f("PageDown", 0.05, 32), f("a", 0.5, 32)];""")
    # Shift moves ten steps: 0.5 + 10/32 at width 32; a stop never leaves [0, 1].
    assert out == [0.40625, 0.34375, 0.51, 0.8125, 1, 0, 1, 0, None]


def test_parse_width(js):
    out = js("""return ["32", 2, 4096, "1", "4097", "3.5", "", "abc", " 64 "]
                .map(M.rampMath.parseWidth);""")
    assert out == [32, 2, 4096, None, None, None, None, None, 64]


def test_documents_drop_editor_ids(js):
    out = js("""const R = M.rampMath;
                const ramp = R.fromDocument({name: "x", width: 16, interpolation: "linear",
                  stops: [{position: 0.5, color: "#FFFFFF"}, {position: 0, color: "#000"}]});
                return [ramp.stops.every((s) => typeof s.id === "string"), R.toDocument(ramp)];""")
    assert out[0] is True
    assert out[1] == {
        "name": "x",
        "interpolation": "linear",
        "color_space": "srgb",
        "width": 16,
        "stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}],
    }


def test_two_tone_reference_table(js):
    """docs/DESIGN.md §2: two-tone, ε = 0.375, W = 32 -> texels 0–11 dark, 12–31 light."""
    out = js("""const R = M.rampMath;
                const ramp = R.fromDocument({stops: [{position: 0, color: "#66667f"},
                                                     {position: 0.375, color: "#ffffff"}]});
                return R.sample(ramp).map((t) => M.color.formatHex(M.color.fromArray(t)));""")
    assert out == ["#66667f"] * 12 + ["#ffffff"] * 20


@pytest.mark.parametrize("interpolation", ["constant", "linear", "smooth", "cubic"])
@pytest.mark.parametrize("color_space", ["srgb", "linear", "oklab"])
def test_sampler_matches_renderer_ramp(js, interpolation, color_space):
    doc = {
        "stops": [
            {"position": 0.0, "color": "#1a1033"},
            {"position": 0.3, "color": "#c0392b80"},
            {"position": 0.3, "color": "#2e86de"},
            {"position": 0.72, "color": "#f6e58d"},
            {"position": 0.9, "color": "#ffffff"},
        ],
        "interpolation": interpolation,
        "color_space": color_space,
        "width": 37,
    }
    got = js("const R = M.rampMath; return R.sample(R.fromDocument(arg));", doc)
    want = Ramp.from_dict(doc).sample()
    assert np.abs(np.array(got) - want).max() < 1e-5


# ------------------------------------------------------------------ store.js


def test_store_undo_redo_and_gestures(js):
    out = js("""const R = M.rampMath;
                const ramp = R.fromDocument({stops: [{position: 0, color: "#000000"},
                                                     {position: 0.5, color: "#ffffff"}]});
                const s = M.store.createStore({ramp, selected: null, view: {}});
                const events = [];
                s.subscribe((_, c) => events.push(Object.keys(c).join("+")));
                const id = ramp.stops[1].id;
                const pos = () => s.get().ramp.stops.find((x) => x.id === id).position;
                s.setRamp({width: 64});
                s.begin();
                for (const p of [0.55, 0.6, 0.7]) {
                  s.setRamp({stops: R.moveStop(s.get().ramp.stops, id, p)});
                }
                s.end();
                const afterDrag = pos();
                s.undo();
                const undone1 = pos();
                s.undo();
                const undone2 = s.get().ramp.width;
                const canUndo = s.canUndo();
                s.redo(); s.redo();
                const redone = [s.get().ramp.width, pos()];
                s.setRamp({width: 64});  // no-op: no history entry
                s.undo();
                const afterNoop = s.get().ramp.width;
                s.setView({mesh: "sphere"});  // never recorded
                return {afterDrag, undone1, undone2, canUndo, redone, afterNoop,
                        canRedo: s.canRedo(), events: events.length};""")
    assert out["afterDrag"] == 0.7
    assert out["undone1"] == 0.5  # a whole drag is one step
    assert out["undone2"] == 32
    assert out["canUndo"] is False
    assert out["redone"] == [64, 0.7]
    assert out["afterNoop"] == 64  # the undo went back over the drag, not the no-op
    assert out["canRedo"] is True


# ------------------------------------------------------------------ schedule.js


def test_latest_only_ignores_stale_results_and_aborts_them(js):
    out = js("""const L = M.schedule.latestOnly();
                const resolvers = [];
                const aborted = [];
                const task = (i) => (signal) => new Promise((resolve) => {
                  signal.addEventListener("abort", () => aborted.push(i));
                  resolvers[i] = resolve;  // a server that ignores the abort
                });
                const p1 = L.run(task(1));
                const p2 = L.run(task(2));
                const p3 = L.run(task(3));
                resolvers[3]("third"); resolvers[1]("first"); resolvers[2]("second");
                const r = await Promise.all([p1, p2, p3]);
                const abortedBefore = [...aborted];
                const failing = await L.run(async () => { throw new Error("boom"); });
                return {r, aborted: abortedBefore,
                        failing: [failing.ok, failing.stale, failing.error.message]};""")
    assert [x["ok"] for x in out["r"]] == [False, False, True]
    assert out["r"][2]["value"] == "third"
    assert all(x["stale"] for x in out["r"][:2])
    assert out["aborted"] == [1, 2]
    assert out["failing"] == [False, False, "boom"]


# ------------------------------------------------------------------ render-request.js, api.js


def _server_defaults():
    """What GET /api/render/defaults answers (the route returns exactly this)."""
    from renderer.render.params import RenderParams, parts_on

    return {"request": RenderParams().to_dict(), "parts_on": parts_on()}


def test_the_default_view_is_the_servers_defaults_and_the_editors_choices(js):
    out = js(
        """const Q = M.renderRequest;
                return [Q.useDefaults(arg), Q.EDITOR_CHOICES];""",
        _server_defaults(),
    )
    view, choices = out
    assert view["camera"] == {"yaw": 30, "pitch": 20, "zoom": 1, "up": "auto"}
    assert view["light"] == {"azimuth": 39, "elevation": 37, "space": "view"}  # [0.5, 0.6, 0.62]
    assert view["outline"]["silhouette"] == {"on": True, "width": 2}
    assert view["outline"]["boundary"] == {"on": False, "width": 1}
    assert view["outline"]["crease"] == {"on": False, "width": 1, "angle": 40}
    assert (view["mesh"], view["background"]) == (choices["mesh"], choices["background"])
    assert (view["shading"], view["mapping"], view["baseColor"]) == ("pixel", "clamped", None)


def test_render_request_names_every_outline_and_the_light(js):
    out = js(
        """const R = M.rampMath, Q = M.renderRequest;
                const ramp = R.fromDocument({stops: [{position: 0, color: "#000000"}]});
                const view = JSON.parse(JSON.stringify(Q.useDefaults(arg)));
                view.outline.crease.on = true;
                view.baseColor = "#ffffff";
                return [Q.renderRequest(ramp, view, [320, 240]), Q.lightDirection(0, 0),
                        Q.lightDirection(90, 0), Q.wrapDegrees(190), Q.wrapDegrees(-180),
                        Q.previewSize(600, 700, 1), Q.previewSize(2000, 1000, 2),
                        Q.previewSize(10, 10, 1)];""",
        _server_defaults(),
    )
    body, d0, d90, w190, w180, s1, s2, s3 = out
    assert body["outline"] == {
        "silhouette": {"width": 2, "color": "#000000"},
        "crease": {"width": 1, "color": "#000000", "angle": 40},
        "material": {"width": 1, "color": "#000000"},
        "boundary": False,
    }
    assert body["light"] == {"azimuth": 39, "elevation": 37, "space": "view"}
    assert body["size"] == [320, 240] and body["base_color"] == "#ffffff"
    assert body["format"] == "png"
    assert body["ramp"]["stops"] == [{"position": 0, "color": "#000000"}]
    assert d0 == [0, 0, 1] and d90 == [1, 0, 0]
    assert w190 == -170 and w180 == 180
    assert s1 == [600, 696] and s2 == [768, 384] and s3 == [64, 64]


def test_a_drag_frame_is_the_full_request_as_a_draft_at_half_the_resolution(js):
    """The server scales outlines and patterns with the resolution (RenderParams.resolution),
    so the editor asks for the same picture, smaller."""
    out = js(
        """const R = M.rampMath, Q = M.renderRequest;
                const ramp = R.fromDocument({stops: [{position: 0, color: "#000000"}]});
                const view = JSON.parse(JSON.stringify(Q.useDefaults(arg)));
                return {full: Q.renderRequest(ramp, view, [576, 728]),
                        draft: Q.draftRequest(ramp, view, [576, 728])};""",
        _server_defaults(),
    )
    assert out["draft"] == {**out["full"], "quality": "draft", "resolution": 0.5}


def test_render_request_sends_the_camera_up_axis(js):
    out = js(
        """const R = M.rampMath, Q = M.renderRequest;
                const ramp = R.fromDocument({stops: [{position: 0, color: "#000000"}]});
                const view = JSON.parse(JSON.stringify(Q.useDefaults(arg)));
                const auto = Q.renderRequest(ramp, view, [64, 64]).camera;
                view.camera.up = "z";
                const z = Q.renderRequest(ramp, view, [64, 64]).camera;
                view.camera.up = "sideways";
                const bad = Q.renderRequest(ramp, view, [64, 64]).camera;
                return [auto, z, bad, Q.UP_AXES];""",
        _server_defaults(),
    )
    auto, z, bad, axes = out
    assert auto == {"yaw": 30, "pitch": 20, "zoom": 1, "up": "auto"}
    assert z["up"] == "z" and bad["up"] == "auto"
    assert axes == ["auto", "y", "z"]


def test_texture_url_is_absolute_under_the_pages_directory(js):
    out = js("""return [M.api.textureUrl("abc"), M.api.textureUrl("a b", "tres")];""")
    assert out[0].startswith("http://127.0.0.1:") and out[0].endswith("/api/ramps/abc/texture.png")
    assert out[1].endswith("/api/ramps/a%20b/texture.tres")


def test_filename_from_content_disposition(js):
    out = js("""const f = M.api.filenameFrom;
                return [f('attachment; filename="lander-two-tone.shd"'),
                        f("attachment; filename=plain.png"),
                        f("attachment; filename=\\"a.txt\\"; filename*=UTF-8''%C3%A9t%C3%A9.tres"),
                        f(null), f("inline")];""")
    assert out == ["lander-two-tone.shd", "plain.png", "été.tres", None, None]


def test_list_of_accepts_bare_and_wrapped_lists(js):
    out = js("""const f = M.api.listOf;
                return [f([1, 2], "x"), f({presets: [3]}, "presets"), f({items: [4]}, "meshes"),
                        f({a: {name: "A"}}, "presets"), f(null, "x")];""")
    assert out == [[1, 2], [3], [4], [{"id": "a", "name": "A"}], []]


def test_live_request_sends_a_waiting_edit_as_soon_as_the_answer_is_in(js):
    """An edit made while a request is in flight leaves when that answer arrives (not an
    interval later: the server would sit idle), and never sooner than ``interval`` after the
    last one left (a fast server is not flooded)."""
    out = js("""let state = 0;
                const sent = [];
                const answered = [];
                const t0 = performance.now();
                const at = () => performance.now() - t0;
                const live = M.schedule.liveRequest(
                  (signal) => {
                    sent.push(at());
                    return new Promise((resolve) => setTimeout(() => resolve(state), 80));
                  },
                  () => answered.push(at()), {interval: 50, maxWait: 1000});
                live.schedule();  // leaves at once
                await new Promise((r) => setTimeout(r, 10));
                state = 1; live.schedule();  // waits for the first answer (~80 ms)
                await new Promise((r) => setTimeout(r, 300));
                const fast = M.schedule.liveRequest(
                  () => { sent.push(at()); return Promise.resolve(0); }, () => {},
                  {interval: 50, maxWait: 1000});
                const before = sent.length;
                fast.schedule();
                await new Promise((r) => setTimeout(r, 5));
                fast.schedule();  // answered already: waits out the interval
                await new Promise((r) => setTimeout(r, 150));
                return {sent, answered, before};""")
    first, second = out["sent"][:2]
    assert second - out["answered"][0] < 15, out  # at once after the answer
    assert second - first >= 75, out
    a, b = out["sent"][out["before"] :]
    assert 45 <= b - a < 100, out


def test_live_request_shows_frames_in_order_and_ends_on_the_newest(js):
    out = js("""let state = 0;
                const results = [];
                const live = M.schedule.liveRequest(
                  (signal) => {
                    const mine = state;
                    return new Promise((resolve) => setTimeout(() => resolve(mine), 60));
                  },
                  (r) => results.push(r.value), {interval: 20, maxWait: 200});
                for (let i = 1; i <= 12; i++) {
                  state = i;
                  live.schedule();
                  await new Promise((r) => setTimeout(r, 15));
                }
                await new Promise((r) => setTimeout(r, 400));
                return results;""")
    assert out[-1] == 12  # the newest edit wins
    assert out == sorted(out)  # never an older frame after a newer one
    assert len(out) >= 2  # frames during the "drag", not only at its end
