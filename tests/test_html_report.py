"""The self-contained HTML report (machdyn.report.html).

Plain tests check the page's structure without a browser; browser tests open the gantry
example's report in headless Chromium (Debian's /usr/bin/chromium, driven by Playwright's
Python package with the system browser; no browser download) and skip with a message where
either is missing. ``MACHDYN_SCREENSHOT=path`` saves the screenshot of the 3D view there
(docs/report-screenshot.png).
"""

import base64
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import machdyn
from machdyn.analysis.sweep import sweep
from machdyn.report import html as report

CHROMIUM = os.environ.get("MACHDYN_CHROMIUM", "/usr/bin/chromium")
#: Flags that start Chromium headless on a machine without network or GPU.
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]
BACKGROUND = (0xF4, 0xF6, 0xF9)  # the 3D view's background colour


@pytest.fixture(scope="module")
def gantry_sweep(gantry):
    return sweep(gantry, [{"X": x} for x in np.linspace(-0.4, 0.4, 21)], n=6,
                 compare_ideal=True)


@pytest.fixture(scope="module")
def gantry_page(gantry, gantry_sweep):
    return report.report_html(gantry, sweep=gantry_sweep)


def page_data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="machdyn-data">(.*?)</script>', page,
                  re.S)
    return json.loads(m.group(1))


# ---------------------------------------------------------------- without a browser
def test_page_is_self_contained(gantry_page):
    # no resource from elsewhere: no src/href to any address, no external script or style
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", gantry_page, re.I)
    assert not re.search(r"<script[^>]*\bsrc=", gantry_page, re.I)
    assert not re.search(r"<link\b", gantry_page, re.I)
    assert "@import" not in gantry_page
    # three.js and the page's script are inline; the policy forbids any request
    assert f"three.js {report.THREE_VERSION}" in gantry_page
    assert "default-src 'none'" in gantry_page
    assert gantry_page.count("<script") == 3


def test_page_shows_the_summary(gantry, gantry_page):
    for body, mass in (("beam", "1030.400"), ("saddle", "263.000"), ("headstock", "813.000")):
        assert f"<td>{body}</td>" in gantry_page and mass in gantry_page
    assert "<b>2106.400</b>" in gantry_page  # total mass (kg)
    for joint in ("y_guides", "y_screw_left", "x_guides", "z_screw"):
        assert f"<td>{joint}</td>" in gantry_page
    assert "-1 … 1 m" in gantry_page and "-0.8 … 0.8 m" in gantry_page
    n_dof = machdyn.prepare(gantry).n_dof
    assert f'<b id="dof">{n_dof}</b>' in gantry_page
    # the poses of the 3D view: the sweep's first, middle and last
    assert "Y = 0 m, X = -0.4 m, Z = 0 m" in gantry_page
    assert "Y = 0 m, X = 0.4 m, Z = 0 m" in gantry_page
    assert "21 poses over X" in gantry_page


def test_page_data_holds_modes_and_plots(gantry_page, gantry_sweep):
    data = page_data(gantry_page)
    scene = data["scene"]
    assert len(scene["poses"]) == 3 and all(len(p["modes"]) == 8 for p in scene["poses"])
    kinds = {m["kind"] for m in scene["meshes"]}
    assert {"beam", "rigid", "carriage", "rail", "screw", "nut", "point"} <= kinds
    for mode in scene["poses"][0]["modes"]:  # shares of bodies and joints add up to one
        assert sum(mode["strain"].values()) == pytest.approx(1.0, abs=1e-9)
    f = [m["frequency_hz"] for m in scene["poses"][0]["modes"]]
    assert f[:6] == pytest.approx(gantry_sweep.frequency_hz[0], rel=1e-9)
    charts = {c["id"]: c for c in data["sweep"]["charts"]}
    assert set(charts) == {"frequencies", "carriage_loads", "carriage_stiffness",
                           "screw_loads", "screw_stiffness"}
    assert len(charts["frequencies"]["series"]) == 12  # 6 curves, load and ideal
    assert len(charts["carriage_loads"]["series"]) == 12  # 3 guides of 4 carriages


def test_sweep_over_two_axes_has_a_slice_per_value_of_the_second(gantry):
    from machdyn.analysis.sweep import grid

    res = sweep(gantry, grid({"X": np.linspace(-0.4, 0.4, 3), "Z": np.array([-0.2, 0.2])}),
                n=3)
    data = page_data(report.report_html(gantry, sweep=res, n_modes=3))["sweep"]
    assert data["xlabel"] == "X (m)" and data["x"] == pytest.approx([-0.4, -0.4, 0, 0, 0.4, 0.4])
    assert [(s["label"], s["poses"]) for s in data["slices"]] == [
        ("Z = -0.2 m", [0, 2, 4]), ("Z = 0.2 m", [1, 3, 5])]


@pytest.fixture(scope="module")
def held_page(gantry):
    """``report --axis Z=-0.2:0.2:5 --pose X=0.3``: every pose names X, which holds one
    value; Z is the axis swept."""
    from machdyn.analysis.sweep import grid

    res = sweep(gantry, [{"X": 0.3} | p for p in grid({"Z": np.linspace(-0.2, 0.2, 5)})],
                n=3, point="tcp")
    assert res.axes == ("X", "Z")
    return report.report_html(gantry, sweep=res, n_modes=3)


def test_a_held_axis_is_not_the_abscissa_of_the_page(held_page):
    """The page's plots are drawn against the swept axis Z, as the PNG figures are (they
    were drawn against X = 0.3 m: every curve one column of dots); X is named as held."""
    data = page_data(held_page)["sweep"]
    assert data["xlabel"] == "Z (m)"
    assert data["x"] == pytest.approx(np.linspace(-0.2, 0.2, 5))
    assert [(s["label"], s["poses"]) for s in data["slices"]] == [("all poses",
                                                                   [0, 1, 2, 3, 4])]
    assert "5 poses over Z (others held at X = 0.3 m, Y = 0 m)" in held_page
    ids = {c["id"] for c in data["charts"]}
    assert {"frequencies", "carriage_loads", "point_stiffness"} <= ids


def test_page_lists_every_warning_escaped(gantry):
    text = Path(gantry.source).read_text().replace("density: 3200", "density: 32")
    model = machdyn.loads(text, "gantry.yaml")
    page = report.report_html(model, pose={"X": 0.1}, notes=["loader: <b>odd</b> & so"])
    assert "density = 32 kg/m³ is below 500 kg/m³" in page
    assert "gantry.yaml:" in page
    assert "loader: &lt;b&gt;odd&lt;/b&gt; &amp; so" in page
    assert 'id="n-warnings">2<' in page
    assert "no sweep in this report" in page and page_data(page)["sweep"] is None


def test_page_size_is_small(gantry_page, column):
    assert len(gantry_page.encode()) < 1_000_000
    col = report.report_html(column, pose={"Z": 0.3})
    assert len(col.encode()) < report.PAGE_LIMIT_BYTES
    meshes = {m["kind"] for m in page_data(col)["scene"]["meshes"]}
    assert {"modal", "nodes", "rigid", "rail", "carriage"} <= meshes


def test_rigid_box_is_the_uniform_box_of_its_inertia(gantry):
    # headstock: 813 kg, a uniform block 0.4 x 0.4 x 1.2 m (I = m (b² + c²) / 12)
    part = machdyn.prepare(gantry).parts["headstock"]
    axes, half = report._principal_box(part, 1e-3)
    sizes = sorted(2 * half)
    assert sizes == pytest.approx([0.4, 0.4, 1.2], rel=2e-3)
    assert np.allclose(np.abs(axes @ axes.T), np.eye(3))


def test_beam_box_is_the_section_rectangle():
    from machdyn.bodies import beam_part
    from machdyn.model.core import BeamBody
    from machdyn.sections import material, rectangle

    body = BeamBody("b", (0, 0, 0), (2, 0, 0), rectangle(0.3, 0.1),
                    material(210e9, 7850, nu=0.3), elements=4)
    verts, tris, node = report._beam_mesh(beam_part(body, 0))
    assert tris.max() < len(verts) and len(node) == len(verts)
    ext = verts.max(axis=0) - verts.min(axis=0)
    assert ext == pytest.approx([2.0, 0.3, 0.1])  # width along local y, height along z


def test_write_report_into_a_folder(tmp_path, gantry):
    out = report.write_report(tmp_path, gantry, n_modes=4)
    assert out == tmp_path / "report.html"
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


# ---------------------------------------------------------------- in a browser
def _browser_or_skip():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("browser tests need Playwright's Python package: pip install '.[test]' "
                    "(it drives the system Chromium; no 'playwright install' needed)")
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        pytest.skip(f"browser tests need Chromium at {CHROMIUM} (Debian: apt-get install "
                    "chromium; or set MACHDYN_CHROMIUM to its path)")
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _browser_or_skip()
    with sync_playwright() as p:
        # Playwright starts it with a new, empty profile of its own (--user-data-dir)
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def gantry_file(tmp_path_factory, gantry_page):
    path = tmp_path_factory.mktemp("report") / "report.html"
    path.write_text(gantry_page, encoding="utf-8")
    return path


@pytest.fixture
def opened(browser, gantry_file):
    """The gantry report open in a fresh page: ``(page, console messages, requests)``."""
    page, messages, requests = _open_report(browser, gantry_file)
    yield page, messages, requests
    page.close()


def _open_report(browser, path):
    """A fresh page with the report at ``path`` loaded and drawn (its script reports
    ready, no error): ``(page, console messages, requests)``."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    messages, requests = [], []
    page.on("console", lambda m: messages.append((m.type, m.text)))
    page.on("pageerror", lambda e: messages.append(("pageerror", str(e))))
    page.on("request", lambda r: requests.append(r.url))
    page.goto(path.as_uri())
    page.wait_for_function("window.machdynReport && (window.machdynReport.ready || "
                           "window.machdynReport.error)", timeout=30_000)
    assert page.evaluate("window.machdynReport.error") is None
    return page, messages, requests


def test_report_loads_without_errors_or_requests(opened, gantry_file):
    page, messages, requests = opened
    page.wait_for_timeout(500)  # a few animation frames
    state = page.evaluate("window.machdynReport.state()")
    assert state["webgl"] and state["frames"] > 1 and state["modes"] == 8
    errors = [m for m in messages if m[0] in ("error", "pageerror")]
    assert errors == []
    assert requests == [gantry_file.as_uri()]
    assert page.evaluate("window.machdynReport.charts()") == [
        "frequencies", "carriage_loads", "carriage_stiffness", "screw_loads",
        "screw_stiffness"]


def test_choosing_another_mode_changes_the_geometry(opened):
    page, messages, _ = opened
    hook = "window.machdynReport"
    page.evaluate(f"{hook}.setPhase(0)")  # sin(0) = 0: the machine at rest
    rest1 = page.evaluate(f"{hook}.geometrySignature()")
    page.evaluate(f"{hook}.setPhase(Math.PI / 2)")  # the largest deflection
    mode1 = page.evaluate(f"{hook}.geometrySignature()")
    page.select_option("#mode", "2")
    mode3 = page.evaluate(f"{hook}.geometrySignature()")
    page.evaluate(f"{hook}.setPhase(0)")
    rest3 = page.evaluate(f"{hook}.geometrySignature()")
    assert page.evaluate(f"{hook}.state().mode") == 2
    assert np.allclose(rest1, rest3, atol=1e-6)  # the same machine at rest
    assert not np.allclose(mode1, rest1, atol=1e-3)
    assert not np.allclose(mode1, mode3, atol=1e-3)  # another mode, another shape
    assert np.max(np.abs(np.subtract(mode1, mode3))) > 0.01
    assert "mode 3:" in page.inner_text("#modeinfo")
    assert [m for m in messages if m[0] in ("error", "pageerror")] == []


def test_screenshot_shows_the_machine(opened, tmp_path):
    from PIL import Image

    page, _, _ = opened
    page.evaluate("window.machdynReport.setPhase(Math.PI / 2)")
    path = tmp_path / "view.png"
    page.locator("#view").screenshot(path=str(path))
    target = os.environ.get("MACHDYN_SCREENSHOT")
    if target:
        shutil.copyfile(path, target)
    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    h, w, _ = img.shape
    assert h > 300 and w > 500
    off = np.abs(img - np.array(BACKGROUND)).sum(axis=2) > 24
    assert 0.03 < off.mean() < 0.9, off.mean()  # the machine fills part of the view
    colours = {tuple(c) for c in (img[off] // 16).tolist()}
    assert len(colours) > 12  # shaded faces in several colours, not one flat blob
    # the machine is in the middle of the view, not cut off at one edge
    ys, xs = np.nonzero(off)
    assert w * 0.2 < xs.mean() < w * 0.8 and h * 0.2 < ys.mean() < h * 0.8


def test_the_report_command_writes_one_page_and_refuses_bad_input(tmp_path, capsys):
    from machdyn.cli import main

    out = tmp_path / "rep"
    assert main(["report", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    page = (out / "report.html").read_text(encoding="utf-8")
    assert info["bytes"] == len(page.encode()) and "<html" in page.lower()
    assert sorted(p.name for p in out.iterdir()) == [".machdyn-output", "report.html"]
    assert main(["report", "--pose", "X=5", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "outside its travel" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()


# ---------------------------------------------------------------- rigid-body surfaces
#: a 0.4 x 0.4 x 1.2 m block around the headstock's centre of mass [0, -0.36, 0.25]: eight
#: corners, six quad faces (split in two each on reading)
BLOCK_OBJ = "\n".join(
    ["# headstock block"]
    + [f"v {x:g} {y:g} {z:g}" for z in (-0.35, 0.85) for y in (-0.56, -0.16)
       for x in (-0.2, 0.2)]
    + ["f 1 3 4 2", "f 5 6 8 7", "f 1 2 6 5", "f 3 7 8 4", "f 1 5 7 3", "f 2 4 8 6"]) + "\n"


def _gantry_with_surface(tmp_path, surface: str, obj: str | None = BLOCK_OBJ):
    src = Path(machdyn.example_path("gantry_zhang2015")).read_text()
    text = src.replace("    inertia: [108.4, 108.4, 21.68]\n",
                       f"    inertia: [108.4, 108.4, 21.68]\n    surface: {surface}\n", 1)
    assert text != src
    if obj is not None:
        (tmp_path / "meshes").mkdir(exist_ok=True)
        (tmp_path / "meshes" / "headstock.obj").write_text(obj)
    path = tmp_path / "gantry.yaml"
    path.write_text(text)
    return path


def test_rigid_body_surface_from_an_obj_file_is_drawn(tmp_path, gantry):
    model = machdyn.load(_gantry_with_surface(tmp_path, "meshes/headstock.obj"))
    body = next(b for b in model.bodies if b.name == "headstock")
    points, tris = body.surface
    assert points.shape == (8, 3) and tris.shape == (12, 3)
    assert body == next(b for b in gantry.bodies if b.name == "headstock")  # analyses alike
    data = page_data(report.report_html(model, pose={"X": 0.1}, n_modes=4))
    head = next(m for m in data["scene"]["meshes"] if m["name"] == "headstock")
    assert head["kind"] == "rigid" and head["surface"] and head["count"] == 8
    drawn = np.frombuffer(base64.b64decode(head["positions"]), "<f4").reshape(-1, 3)
    assert drawn == pytest.approx(points, abs=1e-6)
    saddle = next(m for m in data["scene"]["meshes"] if m["name"] == "saddle")
    assert not saddle["surface"] and saddle["count"] == 24  # still its inertia box


@pytest.mark.parametrize("surface, obj, words", [
    ("meshes/missing.obj", BLOCK_OBJ, ["missing.obj: no such file", "relative to the model"]),
    ("meshes/headstock.obj", "v 0 0 0\nv 1 0 0\n", ["no triangles", "triangle mesh"]),
    ("meshes/headstock.obj", "v 0 0 a\nf 1 2 3\n", ["cannot read the surface"]),
    ("meshes/headstock.step", None, ["Wavefront .obj or an STL"]),
])
def test_a_bad_surface_file_is_a_clear_model_error(tmp_path, surface, obj, words):
    from machdyn.errors import ModelError

    path = _gantry_with_surface(tmp_path, surface, obj)
    with pytest.raises(ModelError) as exc:
        machdyn.load(path)
    text = str(exc.value)
    assert "bodies.headstock.surface" in text and "gantry.yaml:" in text, text
    for w in words:
        assert w in text, text


def test_too_many_surface_triangles_are_refused(tmp_path, monkeypatch):
    from machdyn.errors import ModelError
    from machdyn.model import schema

    monkeypatch.setattr(schema, "MAX_SURFACE_TRIANGLES", 11)
    with pytest.raises(ModelError, match="12 triangles, more than the limit of 11"):
        machdyn.load(_gantry_with_surface(tmp_path, "meshes/headstock.obj"))


def test_a_bad_surface_is_exit_2_on_the_command_line(tmp_path, capsys):
    from machdyn.cli import main

    path = _gantry_with_surface(tmp_path, "meshes/missing.obj")
    assert main(["report", str(path), "--out", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err
    assert "surface" in err and "no such file" in err and "Traceback" not in err


# ---------------------------------------------------------------- FRF, point stiffness, transient
@pytest.fixture(scope="module")
def gantry_frf(gantry):
    from machdyn.analysis.frf import point_frf
    from machdyn.analysis.operating import Stiffness, system_at

    st = machdyn.prepare(gantry)
    system = system_at(st, machdyn.place(st, {"X": -0.1}), Stiffness.LOAD, None, None)
    return point_frf(system, "tcp", ("x", "y", "z"), fmax_hz=300, lines=600,
                     damping=gantry.damping.with_modal(0.02))


@pytest.fixture(scope="module")
def gantry_transient(gantry):
    from machdyn.analysis.transient import simulate
    from machdyn.motion.profiles import Ramp

    return simulate(gantry, {"X": Ramp(-0.1, 0.1, 0.02, 0.12)}, 0.2, dt=5e-4,
                    damping=gantry.damping.with_modal(0.02), points=("tcp",))


@pytest.fixture(scope="module")
def dynamics_page(gantry, gantry_frf, gantry_transient):
    return report.report_html(gantry, pose={"X": -0.1}, n_modes=6, frf=gantry_frf,
                              transient=gantry_transient)


def test_frf_magnitude_phase_and_dynamic_stiffness_in_the_page(dynamics_page, gantry_frf):
    from machdyn.analysis.frf import dynamic_stiffness

    data = page_data(dynamics_page)["frf"]
    charts = {c["id"]: c for c in data["charts"]}
    assert set(charts) == {"frf_magnitude", "frf_phase"}
    mag, phase = charts["frf_magnitude"], charts["frf_phase"]
    assert mag["logx"] and mag["logy"] and not phase.get("logy")
    assert [s["name"] for s in mag["series"]] == ["tcp:x", "tcp:y", "tcp:z"]
    assert data["x"] == pytest.approx(gantry_frf.frequency_hz)
    for k, d in enumerate("xyz"):
        h = gantry_frf.at(f"tcp:{d}")
        assert mag["series"][k]["y"] == pytest.approx(np.abs(h), rel=1e-4)
        assert phase["series"][k]["y"] == pytest.approx(np.degrees(np.angle(h)), abs=0.1)
    ds = dynamic_stiffness(gantry_frf)
    assert [m["x"] for m in mag["marks"]] == pytest.approx([d.frequency_hz for d in ds])
    assert [m["y"] for m in mag["marks"]] == pytest.approx([1 / d.min_N_per_m for d in ds])
    k_min = [d["min_N_per_m"] for d in data["dynamic_stiffness"]]
    assert k_min == pytest.approx([d.min_N_per_m for d in ds])
    assert f"<td>{ds[0].min_N_per_m / 1e6:.4g}</td>" in dynamics_page  # the table, N/µm


def test_sweep_with_a_point_plots_its_static_and_dynamic_stiffness(gantry):
    res = sweep(gantry, [{"X": x} for x in (-0.4, 0.0, 0.4)], n=4, point="tcp")
    data = page_data(report.report_html(gantry, sweep=res, n_modes=4))["sweep"]
    chart = next(c for c in data["charts"] if c["id"] == "point_stiffness")
    ys = {s["name"]: s["y"] for s in chart["series"]}
    comp = np.asarray(res.compliance_m_per_N)
    dyn = np.asarray(res.dynamic_stiffness_N_per_m)
    for i, d in enumerate("xyz"):
        assert ys[f"static {d}"] == pytest.approx(1 / comp[:, i] / 1e6)
        assert ys[f"dynamic {d}"] == pytest.approx(dyn[:, i] / 1e6)
        assert np.all(dyn[:, i] <= 1 / comp[:, i] * (1 + 1e-9))  # dynamic below static


def test_transient_tracking_and_playback_in_the_page(dynamics_page, gantry_transient, gantry):
    tr = gantry_transient
    data = page_data(dynamics_page)["transient"]
    assert data["axes"] == ["X"] and data["points"] == ["tcp"]
    chart = data["charts"][0]
    assert chart["id"] == "tracking_tcp" and data["x"] == pytest.approx(tr.time)
    ys = {s["name"]: s["y"] for s in chart["series"]}
    for i, d in enumerate("xyz"):
        assert ys[f"{d} error"] == pytest.approx(tr.error[:, 0, i] * 1e6, rel=1e-3, abs=1e-3)
        assert ys[f"{d} dynamic (sag removed)"] == pytest.approx(
            tr.dynamic_error[:, 0, i] * 1e6, rel=1e-3, abs=1e-3)
    play = data["playback"]
    n = len(play["time"])
    assert 2 < n <= report.PLAYBACK_FRAMES and play["time"][0] == 0.0
    assert play["time"][-1] == pytest.approx(tr.time[-1])
    # the rigid motion from the command: the saddle's frame moves by X(t) - X(0)
    bodies = page_data(dynamics_page)["scene"]["bodies"]
    s = bodies.index("saddle")
    x_end = play["frames"][-1][s][9] - play["frames"][0][s][9]
    assert x_end == pytest.approx(tr.command[-1, 0] - tr.command[0, 0], abs=1e-9)
    # the elastic motion since t = 0, scaled to a largest translation of 1
    motion = [np.frombuffer(base64.b64decode(m), "<f4").reshape(-1, 6)
              for m in play["motion"]]
    assert np.abs(motion[0]).max() == 0
    peak = max(np.linalg.norm(m[:, :3], axis=1).max() for m in motion)
    assert peak == pytest.approx(1.0, rel=1e-5) and play["peak_m"] > 0
    assert "transient playback" in dynamics_page


def test_page_without_frf_or_transient_says_so(gantry):
    page = report.report_html(gantry, n_modes=3)
    data = page_data(page)
    assert data["frf"] is None and data["transient"] is None
    assert "no FRF in this report" in page and "no transient in this report" in page


def test_simulate_out_writes_the_report(tmp_path, capsys):
    from machdyn.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--move", "X=-0.1:0.1", "--t", "0.02:0.12", "--duration", "0.2",
                 "--dt", "5e-4", "--profile", "ramp", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert str(out / "report.html") in info["files"]
    page = (out / "report.html").read_text(encoding="utf-8")
    data = page_data(page)
    assert "Y = 0 m, X = -0.1 m, Z = 0 m" in page  # the pose at t = 0
    assert data["transient"]["playback"] is not None
    assert data["transient"]["x"][-1] == pytest.approx(0.2)


def test_held_axis_page_draws_every_curve_across_the_swept_axis(browser, held_page,
                                                                tmp_path):
    """In the browser every drawn curve of the held-axis page spans the plot's width (was
    one column of dots: zero width)."""
    path = tmp_path / "report.html"
    path.write_text(held_page, encoding="utf-8")
    page, messages, _ = _open_report(browser, path)
    try:
        widths = page.evaluate("""() => Array.from(document.querySelectorAll(
            "#charts svg[data-chart]")).map((s) => ({id: s.dataset.chart,
            inner: s.querySelector("rect").getBBox().width,
            widths: Array.from(s.querySelectorAll("path")).filter((p) =>
                (p.getAttribute("d") || "").length > 10).map((p) => p.getBBox().width)}))""")
        assert [w["id"] for w in widths][:2] == ["frequencies", "carriage_loads"]
        for chart in widths:
            assert chart["widths"], chart["id"]
            assert min(chart["widths"]) > 0.8 * chart["inner"], chart
        assert [m for m in messages if m[0] in ("error", "pageerror")] == []
    finally:
        page.close()


@pytest.fixture
def dynamics_opened(browser, dynamics_page, tmp_path):
    path = tmp_path / "report.html"
    path.write_text(dynamics_page, encoding="utf-8")
    page, messages, requests = _open_report(browser, path)
    yield page, messages, requests, path
    page.close()


def test_frf_and_transient_charts_draw_and_playback_moves(dynamics_opened):
    page, messages, requests, path = dynamics_opened
    hook = "window.machdynReport"
    charts = {c["id"]: c for c in page.evaluate(f"{hook}.allCharts()")}
    assert set(charts) == {"frf_magnitude", "frf_phase", "tracking_tcp"}
    assert charts["frf_magnitude"]["drawn"] == 3 and charts["frf_magnitude"]["marks"] == 3
    assert charts["frf_phase"]["drawn"] == 3 and charts["tracking_tcp"]["drawn"] == 6
    n = page.evaluate(f"{hook}.state().playback")
    assert n > 2
    page.evaluate(f"{hook}.setTransient(0)")
    start = page.evaluate(f"{hook}.geometrySignature()")
    page.evaluate(f"{hook}.setTransient({n // 2})")
    middle = page.evaluate(f"{hook}.geometrySignature()")
    assert page.evaluate(f"{hook}.state().transient")
    assert "transient playback: t =" in page.inner_text("#modeinfo")
    assert np.max(np.abs(np.subtract(start, middle))) > 0.01  # the machine has moved
    page.select_option("#mode", "1")  # back to a mode shape
    assert not page.evaluate(f"{hook}.state().transient")
    page.wait_for_timeout(300)
    assert [m for m in messages if m[0] in ("error", "pageerror")] == []
    assert requests == [path.as_uri()]
