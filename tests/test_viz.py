"""hybrid_impedance.present.viz: the offline HTML replay, its rendering in a real browser, and
the live viewer on a real local Meshcat server."""

from __future__ import annotations

import asyncio
import base64
import dataclasses
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import matplotlib.image as mpimg
import meshcat
import numpy as np
import pytest
import umsgpack
from tornado.websocket import websocket_connect

from hybrid_impedance import Robot
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.present.viz import LiveViewer, Replay, write_replay_html
from hybrid_impedance.present.viz._offline import MAIN_JS, OfflineWindow
from hybrid_impedance.present.viz.replay import ROOT

CHROMIUM = Path("/usr/bin/chromium")
FPS = 30.0


@pytest.fixture(scope="module")
def runs():
    """1 s of the thesis scenario with the variable and the constant c_2."""
    return {"variable": scenarios.thesis(True, duration=1.0).run(),
            "constant": scenarios.thesis(False, duration=1.0).run()}


@pytest.fixture(scope="module")
def replay_html(runs, tmp_path_factory) -> Path:
    """The two-run replay; the constant run goes through an NPZ file, as the CLI's does."""
    folder = tmp_path_factory.mktemp("replay")
    npz = runs["constant"].save(folder / "constant.npz")
    return write_replay_html({"variable": runs["variable"], "constant": npz},
                             folder / "replay.html", fps=FPS)


def _page_commands(page: str) -> list[dict]:
    block = re.search(r"var commands = \[(.*?)\];", page, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(s)) for s in re.findall(r'"([A-Za-z0-9+/=]+)"',
                                                                        block)]


def _track(clip: dict, name: str) -> list:
    (track,) = [t for t in clip["tracks"] if t["name"] == "." + name]
    return [key["value"] for key in track["keys"]]


# ---------------------------------------------------------------------- offline HTML
def test_html_inlines_meshcat_js_and_holds_the_animation(replay_html, runs):
    page = replay_html.read_text(encoding="utf-8")
    assert MAIN_JS.read_text(encoding="utf-8") in page
    commands = _page_commands(page)
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": 1}
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert all(clip["fps"] == FPS for clip in clips.values())
    offsets = {c["path"]: c["matrix"][12:15] for c in commands if c["type"] == "set_transform"}
    for label, sign in (("variable", -1), ("constant", +1)):
        group = f"/meshcat/{ROOT}/{label}"
        assert np.sign(offsets[group][1]) == sign and offsets[group][0] == offsets[group][2] == 0
        r = runs[label]
        # the end-effector sphere follows x(t): frame 15 shows t = 0.5 s (sample 500)
        ee = _track(clips[f"{group}/robot/visuals/ee_0"], "position")
        assert len(ee) == 30                      # frames at 0, 1/30, ..., 29/30 s (t < 1 s)
        np.testing.assert_allclose(ee[15], r.x[500], atol=1e-5)
        # the arrow: at the EE, along the force on the robot (-F_e = +z on the surface),
        # 0.01 m/N long, shown only in contact
        force = clips[f"{group}/force"]
        visible = _track(force, "visible")
        contact = np.linalg.norm(r.force[np.arange(30) * 1000 // 30], axis=1)
        assert visible == list(contact > 0) and any(visible) and not all(visible)
        k = visible.index(True)
        j = k * 1000 // 30                        # the last sample at or before k / fps
        np.testing.assert_allclose(_track(force, "position")[k], r.x[j], atol=1e-5)
        y_axis = _rotate_y(_track(force, "quaternion")[k])
        np.testing.assert_allclose(y_axis, -r.force[j] / np.linalg.norm(r.force[j]), atol=1e-5)
        length = _track(clips[f"{group}/force/shaft"], "scale")[k][1]
        assert length == pytest.approx(0.01 * np.linalg.norm(r.force[j]), rel=1e-5)


def _rotate_y(quaternion_xyzw) -> np.ndarray:
    """The image of +y under a unit quaternion (x, y, z, w)."""
    x, y, z, w = quaternion_xyzw
    return np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)])


def test_html_references_no_external_url(replay_html):
    page = replay_html.read_text(encoding="utf-8")
    main_js = MAIN_JS.read_text(encoding="utf-8")
    ours = page.replace(main_js, "")
    assert "://" not in ours and "connect(" not in ours and "WebSocket" not in ours
    assert not re.search(r"<(script|img|iframe)[^>]*\ssrc=|<link\b|@import|url\(", ours)
    # meshcat's bundle: the XHTML namespace of createElementNS, and the default address of
    # Viewer.connect(), the live-server websocket, which this page never calls
    urls = set(re.findall(r"\b(?:https?|wss?|ftp)://[^\s\"'`<>()\\]+", main_js))
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}"}, urls


# ---------------------------------------------------------------------- real browser
def _screenshot(page: Path, png: Path, size: str = "1000,700") -> list[str]:
    """Open ``page`` in headless Chromium, write a screenshot (``size``: width,height in
    pixels), return the JS error lines."""
    profile = tempfile.mkdtemp(prefix="chromium-")
    try:
        done = subprocess.run(
            [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--enable-unsafe-swiftshader", "--enable-logging=stderr", "--v=0",
             f"--user-data-dir={profile}", f"--screenshot={png}", f"--window-size={size}",
             "--virtual-time-budget=3000", page.resolve().as_uri()],
            capture_output=True, text=True, timeout=90, start_new_session=True)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert done.returncode == 0 and png.exists(), done.stderr[-2000:]
    return [line for line in done.stderr.splitlines() if "Uncaught" in line]


@pytest.mark.skipif(not CHROMIUM.exists() and not os.environ.get("CI"),
                    reason="the browser test needs /usr/bin/chromium (apt-get install chromium); "
                    "in CI (CI set) it fails instead of skipping")
def test_replay_renders_in_headless_chromium(replay_html, runs, tmp_path):
    # the empty scene: the same page (camera, background, legend) with the runs deleted
    replay = Replay(runs, fps=FPS)
    window = OfflineWindow()
    vis = meshcat.Visualizer(window=window)
    replay.draw(vis)
    vis[ROOT].delete()
    empty = tmp_path / "empty.html"
    empty.write_text(replay.page(window.tree), encoding="utf-8")

    assert _screenshot(replay_html, tmp_path / "replay.png") == []
    assert _screenshot(empty, tmp_path / "empty.png") == []
    drawn = mpimg.imread(tmp_path / "replay.png")[..., :3]
    blank = mpimg.imread(tmp_path / "empty.png")[..., :3]
    changed = np.abs(drawn - blank).sum(axis=-1) > 0.1
    assert changed.mean() > 0.02, f"only {changed.mean():.1%} of the pixels show the scene"
    # the constant-c_2 arm is drawn in orange (#ff7f0e), which the empty page has only in its
    # legend swatch: the robot itself is on the page
    def orange(image):
        r, g, b = image[..., 0], image[..., 1], image[..., 2]
        return int(((r > 0.75) & (g > 0.3) & (g < 0.65) & (b < 0.3)).sum())

    assert orange(drawn) - orange(blank) > 500, "the orange arm is not drawn"


@pytest.mark.skipif(not CHROMIUM.exists() and not os.environ.get("CI"),
                    reason="the browser test needs /usr/bin/chromium (apt-get install chromium); "
                    "in CI (CI set) it fails instead of skipping")
def test_js_errors_are_detected(tmp_path):
    """The 'Uncaught' check above is not vacuous: a failing page reports one."""
    page = tmp_path / "broken.html"
    page.write_text("<html><body><script>undefined_function_xyz();</script></body></html>")
    errors = _screenshot(page, tmp_path / "broken.png")
    assert any("undefined_function_xyz" in line for line in errors)


@pytest.fixture(scope="module")
def wall_replays(tmp_path_factory) -> dict[str, Path]:
    """The wall pair's replay page (0.3 s) of the Panda and of the UR5, and an empty page
    (the same camera, background and legend, no runs) for each."""
    folder = tmp_path_factory.mktemp("wall")
    pages = {}
    for arm in ("panda", "ur5"):
        runs = {kind: scenarios.wall(arm, variable_c2=kind == "variable", duration=0.3).run()
                for kind in ("variable", "constant")}
        replay = Replay(runs, fps=FPS)
        pages[arm] = replay.save_html(folder / f"{arm}.html")
        window = OfflineWindow()
        vis = meshcat.Visualizer(window=window)
        replay.draw(vis)
        vis[ROOT].delete()
        pages[f"{arm}-empty"] = folder / f"{arm}-empty.html"
        pages[f"{arm}-empty"].write_text(replay.page(window.tree), encoding="utf-8")
    return pages


def test_each_ur5_visual_is_placed_where_pinocchio_places_it():
    """Every vertex of every UR5 mesh, as the page stores it and at the pose it is drawn,
    lands where Pinocchio's own visual model (example-robot-data's loader) puts it."""
    from example_robot_data.robots_loader import ROBOTS
    from meshcat.servers.tree import find_node

    from hybrid_impedance.present.viz.scene import RobotDrawing, mesh_arrays

    reference = ROBOTS["ur5"]().robot
    q = np.array([0.3, -1.1, 1.4, -0.7, 0.9, 0.2])
    pin_data = reference.model.createData()
    import pinocchio as pin

    pin.forwardKinematics(reference.model, pin_data, q)
    pin.updateGeometryPlacements(reference.model, pin_data, reference.visual_model,
                                 reference.visual_data)
    window = OfflineWindow()
    RobotDrawing(Robot.load("ur5"), meshcat.Visualizer(window=window), 0x1F77B4).draw(q)
    checked = 0
    for g, placement in zip(reference.visual_model.geometryObjects,
                            reference.visual_data.oMg, strict=True):
        vertices, _ = mesh_arrays(g.geometry)
        expected = vertices @ placement.rotation.T + placement.translation
        node = find_node(window.tree, ["meshcat", "robot", "visuals", g.name])
        geometry = umsgpack.unpackb(node.object)["object"]["geometries"][0]
        key = geometry["data"]["attributes"]["position"]["array"].split(":", 1)[1]
        stored = np.frombuffer(window.buffers[key].data, dtype=np.float32).reshape(-1, 3)
        matrix = np.array(umsgpack.unpackb(node.transform)["matrix"]).reshape(4, 4).T
        drawn = stored @ matrix[:3, :3].T + matrix[:3, 3]
        np.testing.assert_allclose(drawn, expected, atol=2e-5, err_msg=g.name)
        checked += 1
    assert checked == 7                      # base, shoulder, upper arm, forearm, 3 wrists


def test_a_mesh_is_stored_once_per_page_however_many_arms_use_it(wall_replays):
    page = wall_replays["panda"].read_text(encoding="utf-8")
    table = json.loads(re.search(r"var buffers = (\{.*?\});\n", page, re.S).group(1))
    used = {label: set() for label in ("variable", "constant")}
    for command in _page_commands(page):
        for label in used:
            if command.get("path", "").startswith(f"/meshcat/{ROOT}/{label}/"):
                used[label] |= set(re.findall(r"@buffer:([0-9a-f]{24})", str(command)))
    assert used["variable"] == used["constant"] == set(table)          # two arms, one copy
    assert wall_replays["panda"].stat().st_size <= 8_000_000


def _scene_pixels(page: Path, empty: Path, folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """Screenshots of a replay and of its empty page in a 16:10 window; returns (image, pixels
    that differ)."""
    assert _screenshot(page, folder / "page.png", "1280,800") == []
    assert _screenshot(empty, folder / "empty.png", "1280,800") == []
    drawn = mpimg.imread(folder / "page.png")[..., :3]
    blank = mpimg.imread(folder / "empty.png")[..., :3]
    return drawn, np.abs(drawn - blank).sum(axis=-1) > 0.1


def _hue_share(image: np.ndarray, mask: np.ndarray, color: int) -> float:
    """Share of the masked pixels whose hue is within 12° of ``color``'s (a shaded surface
    of that colour keeps its hue)."""
    import matplotlib.colors as mcolors

    hsv = mcolors.rgb_to_hsv(image[mask])
    target = mcolors.rgb_to_hsv(np.array([(color >> s & 255) / 255 for s in (16, 8, 0)]))
    near = np.abs((hsv[:, 0] - target[0] + 0.5) % 1.0 - 0.5) < 12 / 360
    return float((near & (hsv[:, 1] > 0.4)).mean())


@pytest.mark.skipif(not CHROMIUM.exists() and not os.environ.get("CI"),
                    reason="the browser test needs /usr/bin/chromium (apt-get install chromium); "
                    "in CI (CI set) it fails instead of skipping")
@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_mesh_arms_are_tinted_and_framed(wall_replays, arm, tmp_path):
    image, scene = _scene_pixels(wall_replays[arm], wall_replays[f"{arm}-empty"], tmp_path)
    rows = np.flatnonzero(scene.mean(axis=1) > 0.01)
    assert rows[-1] - rows[0] >= 0.5 * scene.shape[0], "the scene fills under half the height"
    for color in (0x1F77B4, 0xFF7F0E):        # the legend's colours: variable, constant
        assert _hue_share(image, scene, color) > 0.03, f"no arm drawn in #{color:06x}"


def test_a_diverged_runs_arrow_is_clipped_and_the_run_marked(runs):
    from hybrid_impedance.present.viz.replay import MAX_ARROW

    blown = dataclasses.replace(runs["constant"], force=runs["constant"].force * 1e4)
    replay = Replay({"ok": runs["variable"], "blown": blown}, fps=FPS,
                    marks={"blown": "diverged at t = 0.9 s"})
    window = OfflineWindow()
    replay.draw(meshcat.Visualizer(window=window))
    commands = _page_commands(replay.page(window.tree, window.buffers))
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    lengths = [v[1] for v in _track(clips[f"/meshcat/{ROOT}/blown/force/shaft"], "scale")]
    assert max(lengths) == pytest.approx(MAX_ARROW) and max(lengths) < 0.01 * np.abs(
        blown.force).max()
    assert "blown <b style=\"color:#b00\">diverged at t = 0.9 s</b>" in replay.legend_html()


# ---------------------------------------------------------------------- live viewer
@pytest.fixture
def live():
    viewer = LiveViewer.for_scenario(scenarios.thesis(duration=1.0), fps=FPS)
    yield viewer
    viewer.close()


def _listening_addresses(pid: int) -> list[str]:
    """Local addresses 'a.b.c.d:port' (or IPv6 hex) of the TCP sockets process ``pid`` listens
    on, from /proc."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        target = fd.readlink().as_posix() if fd.is_symlink() else ""
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for row in Path(table).read_text().splitlines()[1:]:
            local, state, inode = row.split()[1], row.split()[3], row.split()[9]
            if state == "0A" and inode in inodes:                       # 0A: LISTEN
                host, port = local.split(":")
                if len(host) == 8:
                    host = ".".join(str(int(host[i:i + 2], 16)) for i in (6, 4, 2, 0))
                found.append(f"{host}:{int(port, 16)}")
    return found


def test_live_server_listens_on_loopback_only(live):
    process = live.server.process
    addresses = _listening_addresses(process.pid)
    assert len(addresses) == 2, addresses                      # zmq commands + web/websocket
    assert all(a.startswith("127.0.0.1:") for a in addresses), addresses
    assert live.url.startswith("http://127.0.0.1:")
    live.close()
    assert process.poll() is not None                          # the server is gone


async def _receive(connection, predicate, timeout: float = 5.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        raw = await asyncio.wait_for(connection.read_message(), deadline - time.monotonic())
        assert raw is not None, "websocket closed"
        message = umsgpack.unpackb(raw)
        if predicate(message):
            return message


def test_live_updates_arrive_and_are_decimated(live):
    robot = Robot.load("cool_arm_3dof")
    ee_node = "/meshcat/live/robot/visuals/ee_0"

    async def check():
        port = re.match(r"http://127\.0\.0\.1:(\d+)/", live.url).group(1)
        connection = await websocket_connect(f"ws://127.0.0.1:{port}/")
        # a new page first gets the scene drawn so far: the robot and the obstacles
        await _receive(connection, lambda m: m["type"] == "set_object"
                       and m["path"] == "/meshcat/live/obstacles/wall")
        # 2 s of a 1 kHz loop with fps = 30: 60 frames, each sent to the page
        drawn, sent = 0, {}
        for k in range(2000):
            q = np.array([0.3, 0.4 + 0.2 * k / 2000, -0.8])
            force = np.array([0.0, 0.0, -20.0])
            if live.update(k * 1e-3, q, robot.ee_position(q), force):
                drawn += 1
                sent[drawn] = robot.ee_position(q)
        assert drawn == live.frames == 60
        received = []                 # up to the arrow of the 60th frame (drawn after the robot)
        while sum(m["path"] == "/meshcat/live/force" and m["type"] == "set_transform"
                  for m in received) < 60:
            received.append(await _receive(connection, lambda m: True))
        ee = [m for m in received if m["path"] == ee_node]
        assert len(ee) == 60 and all(m["type"] == "set_transform" for m in ee)
        for n, message in enumerate(ee, start=1):
            np.testing.assert_allclose(np.reshape(message["matrix"], (4, 4)).T[:3, 3], sent[n],
                                       atol=1e-9)
        arrow = [m for m in received if m["path"] == "/meshcat/live/force"]
        shown = [m["value"] for m in arrow if m["type"] == "set_property"]
        assert shown[-1] is True                         # hidden when drawn, shown in contact
        connection.close()

    asyncio.run(asyncio.wait_for(check(), 30))


def test_live_view_draws_30_frames_per_simulated_second_of_each_run(live):
    """Its cost to the physics is measured in benchmarks/bench_live_view.py."""
    scenario = scenarios.thesis(duration=1.0)
    frames = live.frames
    for _ in range(3):
        simulator, q0 = scenario.build()
        simulator.run(q0, viewer=live)                    # the simulator's own viewer hook
    assert live.frames - frames == 90                 # 30 per run: each restarts at t = 0


def test_links_without_visuals_are_drawn_as_primitives(tmp_path):
    from hybrid_impedance.present.viz.scene import visual_model

    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
                'iyz="0" izz="0.01"/></inertial>')
    limit = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'
    path = tmp_path / "bare.urdf"
    path.write_text(f"""<?xml version="1.0"?><robot name="bare"><link name="base"/>
      <link name="l1">{inertial}</link><link name="l2">{inertial}</link><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/>{limit}</joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
        <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{limit}</joint>
      <joint name="jt" type="fixed"><parent link="l2"/><child link="tip"/>
        <origin xyz="0.25 0 0"/></joint></robot>""")
    geometry = visual_model(Robot.from_urdf(path, ee_frame="tip"))
    rods = {g.parentJoint: g for g in geometry.geometryObjects if "rod" in g.name}
    assert sorted(rods) == [1, 2]                            # every joint is visible
    np.testing.assert_allclose(rods[1].placement.translation, [0, 0, 0.15])   # to j2's origin
    np.testing.assert_allclose(rods[2].placement.translation, [0.125, 0, 0])  # to the tip
    assert rods[2].geometry.halfLength == pytest.approx(0.125)
