"""The meshcat scene, the static page, the server's shutdown, and a real headless-browser check."""

import base64
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from orthoglide_pin import PROTOTYPE, ClosureSolver, OrthoglideModel, commanded_actuators
from orthoglide_pin.cli import main
from orthoglide_pin.errors import OrthoglideError
from orthoglide_pin.machine.gauges import READINGS
from orthoglide_pin.machine.postures import tcp_position

from .utils import owned, read_until, start_cli

viewer = pytest.importorskip("orthoglide_pin.viewer")


def meshcat_children() -> list[int]:
    """Meshcat server processes started by this test process."""
    me, found = os.getpid(), []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == me and "meshcat" in cmdline:
            found.append(int(entry.name))
    return found


@pytest.fixture(scope="module")
def server():
    srv = viewer.MeshcatServer()
    yield srv
    srv.close()


def decoded_commands(html: str) -> list[dict]:
    import umsgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_scene_holds_mechanism_gauges_and_tcp(server):
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="XMax")
    om = OrthoglideModel.from_geometry(PROTOTYPE)
    q = ClosureSolver(om).solve(commanded_actuators(PROTOTYPE, "XMax")).q
    tcp = tcp_position(om, om.model.createData(), q)
    np.testing.assert_allclose(info.nodes["orthoglide/extras/tcp"][:3, 3], tcp, atol=1e-12)
    np.testing.assert_allclose(tcp, [0.06, 0, 0], atol=1e-12)
    gauges = {name[:2] for name in READINGS}
    for key in gauges:
        stem = info.nodes[f"orthoglide/extras/gauges/{key}/stem"]
        leg_axis = "xyz".index(key[1])
        # at the leg's middle at Zero: coordinate (L + 2r)/2 along the leg's axis
        assert stem[leg_axis, 3] == pytest.approx((PROTOTYPE.L + 2 * PROTOTYPE.r) / 2, abs=1e-9)
    for leg in "xyz":
        assert f"orthoglide/extras/axes/{leg}" in info.nodes
    assert info.arrow_scale is None

    commands = decoded_commands(viewer.static_page(server.vis))
    paths = {c.get("path") for c in commands}
    assert any(p.startswith("/meshcat/orthoglide/mechanism/visuals/") for p in paths if p)
    tcp_cmds = [c for c in commands if c.get("path") == "/meshcat/orthoglide/extras/tcp" and c["type"] == "set_transform"]
    matrix = np.array(tcp_cmds[-1]["matrix"]).reshape(4, 4).T  # column-major
    np.testing.assert_allclose(matrix[:3, 3], tcp, atol=1e-9)


def test_sensitivity_arrows_are_scaled_jacobian_entries(server):
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="Zero", parameter="axis_tilt_y_a", exaggerate=2.0, closure="rigid")
    from orthoglide_pin.study.sensitivity import ReadingSensitivity

    J = ReadingSensitivity(PROTOTYPE).jacobian(("axis_tilt_y_a",))[:, 0] * 1e3 * np.pi / 180  # mm/deg
    assert "mm/deg" in info.arrow_caption and "+ 2 deg" in info.arrow_caption
    longest = 0.0
    for k, name in enumerate(READINGS):
        shaft = info.nodes.get(f"orthoglide/extras/sensitivity/{name}/shaft")
        head = info.nodes.get(f"orthoglide/extras/sensitivity/{name}/head")
        if abs(J[k]) * info.arrow_scale < 1e-6:
            assert shaft is None
            continue
        # arrow tip = head centre + half the head along the measuring direction
        start_to_tip = info.arrow_scale * abs(J[k])
        longest = max(longest, start_to_tip)
        assert shaft is not None and head is not None
    assert longest == pytest.approx(viewer.ARROW_MAX)


def test_animation_is_baked_into_the_static_page(server):
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, animate=True, frames_per_move=3)
    assert info.posture == "animation"
    commands = decoded_commands(viewer.static_page(server.vis))
    animations = [c for c in commands if c.get("type") == "set_animation"]
    assert animations and len(animations[-1]["animations"]) > 10
    assert viewer.EXPERIMENT_ORDER[:4] == ("Zero", "XMax", "XMin", "Zero")


def test_key_frames_are_what_meshcat_bakes_from_the_drawn_matrices(server):
    """The animation's tracks as :func:`viewer.key_frame` writes them (Pinocchio's quaternions)
    against meshcat's own animation frames fed the matrices :meth:`_Mechanism.show` draws,
    for the elastic mechanism at postures of the experiment: the same clips, tracks and
    frames, the same values to rounding."""
    from meshcat.animation import Animation

    from orthoglide_pin.machine.elastic_closure import closure_solver
    from orthoglide_pin.machine.machine import Machine

    server.vis.delete()
    machine = Machine(PROTOTYPE)
    solver = closure_solver(machine, "elastic")
    mechanism = viewer._Mechanism(server.vis, machine, "mechanism", solver)
    ours, meshcats = Animation(default_framerate=5), Animation(default_framerate=5)
    clips, root = mechanism.clips(ours), mechanism.viz.viewer
    for frame, posture in enumerate(("Zero", "XMax", "YMin", "ZMax", "XMin")):
        placements = mechanism.placements(solver.solve(commanded_actuators(PROTOTYPE, posture)).q)
        viewer.key_frame(clips, frame, placements)
        mechanism.viz.viewer = meshcats.at_frame(server.vis, frame)
        mechanism.show(placements)
        mechanism.viz.viewer = root
    ours, meshcats = ours.lower(), meshcats.lower()
    assert [c["path"] for c in ours] == [c["path"] for c in meshcats]
    assert len(ours) == len(machine.visual_model().geometryObjects)
    for a, b in zip(ours, meshcats):
        assert (a["clip"]["fps"], a["clip"]["name"]) == (b["clip"]["fps"], b["clip"]["name"])
        assert [(t["name"], t["type"]) for t in a["clip"]["tracks"]] == [(t["name"], t["type"]) for t in b["clip"]["tracks"]]
        for ta, tb in zip(a["clip"]["tracks"], b["clip"]["tracks"]):
            assert [k["time"] for k in ta["keys"]] == [k["time"] for k in tb["keys"]] == list(range(5))
            values, expected = (np.array([k["value"] for k in t["keys"]]) for t in (ta, tb))
            if ta["name"] == ".quaternion":
                # q and -q are one rotation (three.js interpolates along the shorter arc either
                # way); both make w >= 0, which leaves the sign free where w = 0 to rounding
                # (bars turned by half a turn): align meshcat's on ours before comparing.
                assert np.all(values[:, 3] >= 0.0)
                expected = expected * np.sign(np.sum(values * expected, axis=1))[:, None]
            np.testing.assert_allclose(values, expected, rtol=0, atol=1e-12)


def test_bad_scene_arguments():
    for kwargs in ({"posture": "WMax"}, {"parameter": "drho_w"}, {"parameter": "drho_x", "exaggerate": 0.0}):
        with pytest.raises(OrthoglideError):
            viewer.check_scene_arguments(
                PROTOTYPE, kwargs.get("posture", "Zero"), False, kwargs.get("parameter"), kwargs.get("exaggerate", 1.0)
            )


def test_server_shuts_down_and_listens_on_this_machine_only():
    import psutil

    srv = viewer.MeshcatServer()
    proc = srv.process
    assert proc.poll() is None
    port = int(re.search(r":(\d+)/static/$", srv.url).group(1))
    listening = {c.laddr for c in psutil.Process(proc.pid).net_connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
    assert ("127.0.0.1", port) in listening, listening
    assert all(address.ip == "127.0.0.1" for address in listening), listening
    srv.close()
    assert proc.poll() is not None


def test_view_cli_writes_a_static_page_and_leaves_no_server(tmp_path, capsys):
    before = meshcat_children()  # the module's own server, if it runs
    page = tmp_path / "xmax.html"
    assert main(["view", "--html", str(page), "--param", "drho_x"]) == 0
    html = page.read_text()
    assert "<html>" in html and "drho_x" in html
    assert meshcat_children() == before
    assert main(["view", "--html", str(page)]) == 1  # refuses to overwrite
    assert "refusing to overwrite" in capsys.readouterr().err
    assert page.read_text() == html
    assert main(["view", "--html", str(page), "--force", "--posture", "Nowhere"]) == 1
    assert main(["view", "--html", str(tmp_path / "missing" / "x.html")]) == 1
    assert main(["view", "--html", str(tmp_path / "k.html"), "--param", "drho_x", "--exaggerate", "-1"]) == 1
    assert meshcat_children() == before
    assert not (tmp_path / "k.html").exists()


def find_chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def test_static_page_renders_the_mechanism_in_a_real_headless_browser(tmp_path):
    browser = find_chromium()
    if browser is None:
        pytest.skip("no Chromium on this machine: .ci/run installs Debian's chromium; apt-get install chromium")
    import matplotlib.image

    page = tmp_path / "xmax.html"
    assert main(["view", "--html", str(page), "--posture", "XMax"]) == 0
    shot = tmp_path / "xmax.png"
    subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={tmp_path / 'profile'}",
            "--window-size=1000,800",
            "--virtual-time-budget=10000",
            f"--screenshot={shot}",
            page.as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=180,
    )
    print(f"screenshot of the XMax posture: {shot}")
    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    # The background is a vertical gradient: each row's median colour is background.
    background = np.median(image, axis=1, keepdims=True)
    drawn = np.any(np.abs(image - background) > 40, axis=-1)
    drawn[:30, :] = False  # meshcat's "Open Controls" bar
    fraction = drawn.mean()
    assert fraction > 0.02, f"only {fraction:.2%} of the pixels differ from the background"
    # and the drawing has the mechanism's colours: the red, green and blue carriages
    pixels = image[drawn]
    for channel in range(3):
        others = [c for c in range(3) if c != channel]
        strong = (pixels[:, channel] > 150) & np.all(pixels[:, others] < 120, axis=1)
        assert strong.sum() > 100, f"no carriage of colour channel {channel} in the screenshot"


def children(pid: int) -> list:
    """The live child processes of ``pid`` (psutil handles; pid reuse is detected)."""
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def wait_until_gone(processes: list, timeout: float = 30.0) -> list:
    """Wait for the processes to end (psutil waits on each; no fixed sleep); return the survivors."""
    import psutil

    _, alive = psutil.wait_procs(processes, timeout=timeout)
    return alive


def start_view(*options: str) -> subprocess.Popen:
    """``orthoglide view OPTIONS`` as the test's child (it writes nothing without ``--html``)."""
    return start_cli(Path(__file__).parent, "view", *options)


def test_live_view_serves_until_ctrl_c_then_shuts_the_server_down():
    import signal

    with owned(start_view("--posture", "YMin")) as proc:
        text = read_until(proc.stdout, "Ctrl-C")  # the event: the URL is announced
        assert re.search(r"meshcat scene at http://127\.0\.0\.1:\d+/static/ \(posture: YMin, elastic closure\)", text), text
        servers = [c for c in children(proc.pid) if "meshcat" in " ".join(c.cmdline())]
        assert servers, "no meshcat server is running while the scene is served"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
        assert "Traceback" not in proc.stderr.read()
        assert wait_until_gone(servers) == []


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_signal_while_the_server_starts_leaves_no_server_and_no_traceback(signum):
    """Issue 11 item 4: interrupted as soon as the server process exists (the event)."""
    import signal
    import time

    import psutil

    with owned(start_view("--posture", "Zero")) as proc:
        try:
            servers: list = []
            while not servers and proc.poll() is None:  # the event: a server child appears
                servers = [c for c in children(proc.pid) if "meshcat" in " ".join(c.cmdline())]
                time.sleep(0.002)  # a polling interval, not a wait for something to have happened
            proc.send_signal(getattr(signal, signum))
            code = proc.wait(timeout=60)
            err = proc.stderr.read()
            assert code in (0, 128 + getattr(signal, signum)), err  # 0: it was already serving
            assert "Traceback" not in err, err
            assert wait_until_gone(servers) == [], "a meshcat server outlived the command"
            for server in servers:
                assert not server.is_running()
        except psutil.NoSuchProcess:  # a server that ended while being inspected: fine
            pass


def test_the_server_dies_with_its_parent_even_on_sigkill():
    import signal
    import sys

    import psutil

    code = (
        "from orthoglide_pin.viewer import MeshcatServer\n"
        "server = MeshcatServer()\n"
        "print(server.process.pid, flush=True)\n"
        "import time; time.sleep(600)\n"
    )
    with owned(subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)) as proc:
        server = psutil.Process(int(proc.stdout.readline()))
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        assert wait_until_gone([server]) == [], "the meshcat server survived its parent's SIGKILL"
