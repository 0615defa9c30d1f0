"""The viewer on the elastic closure (default) and under a load (``view --wrench ... --exaggerate K``)."""

import base64
import math
import re

import numpy as np
import pinocchio as pin
import pytest

from orthoglide_pin.cli import main
from orthoglide_pin.machine.elastostatics import ElastostaticModel, make_loads
from orthoglide_pin.machine.geometry import PROTOTYPE
from orthoglide_pin.machine.machine import Machine
from orthoglide_pin.machine.postures import commanded_actuators

viewer = pytest.importorskip("orthoglide_pin.viewer")

TILTED = PROTOTYPE.with_parameter("axis_tilt_x_a", math.radians(0.1))
WRENCH = (20.0, -10.0, -100.0, 1.0, 0.5, -2.0)


@pytest.fixture(scope="module")
def server():
    srv = viewer.MeshcatServer()
    yield srv
    srv.close()


def drawn(vis) -> dict[str, np.ndarray]:
    """Path -> last 4x4 transform set, decoded from the static page."""
    import umsgpack

    html = viewer.static_page(vis)
    out = {}
    for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html):
        command = umsgpack.unpackb(base64.b64decode(blob))
        if command.get("type") == "set_transform":
            out[command["path"]] = np.array(command["matrix"]).reshape(4, 4).T  # column-major
    return out


def visual(transforms: dict, group: str, name: str) -> np.ndarray:
    return transforms[f"/meshcat/orthoglide/{group}/visuals/{name}"]


def on_body(geometry, frame: str, visual_name: str, q_rigid=None) -> pin.SE3:
    """Placement of a visual object relative to a frame of the same rigid body (rigid model)."""
    machine = Machine(geometry)
    model, data = machine.model, machine.model.createData()
    q = machine.solver.solve(commanded_actuators(geometry, "Zero")).q if q_rigid is None else q_rigid
    pin.framesForwardKinematics(model, data, np.asarray(q))
    gm = machine.visual_model()
    g = gm.geometryObjects[gm.getGeometryId(visual_name)]
    return data.oMf[model.getFrameId(frame)].inverse() * data.oMi[g.parentJoint] * g.placement


def vjm_frame(model: ElastostaticModel, result, frame: str) -> pin.SE3:
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, np.asarray(result.q))
    return data.oMf[model.frame_id(frame)]


def test_elastic_drawing_equals_the_rigid_one_on_the_prototype(server):
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="YMax")
    assert info.closure == "elastic"
    elastic = drawn(server.vis)
    server.vis.delete()
    assert viewer.build_scene(server.vis, PROTOTYPE, posture="YMax", closure="rigid").closure == "rigid"
    rigid = drawn(server.vis)
    mechanism = [p for p in rigid if "/orthoglide/mechanism/visuals/" in p]
    assert len(mechanism) > 20
    for path in mechanism:
        np.testing.assert_allclose(elastic[path], rigid[path], atol=1e-12)


def test_elastic_drawing_puts_each_body_where_the_equilibrium_puts_it(server):
    """Over-constrained: the drawn platform and distal short sides sit on the VJM frames of their bodies."""
    server.vis.delete()
    viewer.build_scene(server.vis, TILTED, posture="XMax")
    transforms = drawn(server.vis)
    model = ElastostaticModel(TILTED)
    result = model.solve(commanded_actuators(TILTED, "XMax"))
    for frame, name in (("tcp", "platform_0"), ("x_C", "x_distal_0"), ("y_C", "y_distal_0"), ("z_C", "z_distal_0")):
        expected = vjm_frame(model, result, frame) * on_body(TILTED, frame, name)
        np.testing.assert_allclose(visual(transforms, "mechanism", name), expected.homogeneous, atol=1e-12)


def test_wrench_draws_the_deflection_k_times_over_the_unloaded_ghost(server):
    k = 400.0
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="Zero", wrench=WRENCH, gravity=True, exaggerate=k)
    transforms = drawn(server.vis)
    model = ElastostaticModel(PROTOTYPE)
    rho = commanded_actuators(PROTOTYPE, "Zero")
    unloaded = model.solve(rho)
    loaded = model.solve(rho, make_loads(tcp_wrench=WRENCH, gravity=(0.0, 0.0, -9.80665)))
    deflection = loaded.tcp - unloaded.tcp
    assert np.linalg.norm(deflection) > 1e-6  # a few micrometres: K makes it visible
    np.testing.assert_allclose(info.tcp_deflection, deflection, atol=1e-15)
    assert info.exaggeration == k and "deflections x400" in info.arrow_caption and "elastic closure" in info.arrow_caption
    np.testing.assert_allclose(info.nodes["orthoglide/extras/tcp"][:3, 3], unloaded.tcp + k * deflection, atol=1e-12)
    np.testing.assert_allclose(info.nodes["orthoglide/extras/tcp_unloaded"][:3, 3], unloaded.tcp, atol=1e-12)
    # the platform: the ghost at the unloaded equilibrium, the drawn one moved by K times its
    # displacement (origin shift times K, rotation vector times K)
    offset = on_body(PROTOTYPE, "tcp", "platform_0")
    before = vjm_frame(model, unloaded, "tcp") * offset
    after = vjm_frame(model, loaded, "tcp") * offset
    np.testing.assert_allclose(visual(transforms, "ghost", "platform_0"), before.homogeneous, atol=1e-12)
    shown = visual(transforms, "mechanism", "platform_0")
    np.testing.assert_allclose(shown[:3, 3] - before.translation, k * (after.translation - before.translation), atol=1e-12)
    rotation = pin.log3(after.rotation @ before.rotation.T)
    np.testing.assert_allclose(pin.log3(shown[:3, :3] @ before.rotation.T), k * rotation, atol=1e-10)
    assert np.linalg.norm(rotation) > 1e-7
    # each carriage rides on its actuator's spring: it moves K times the spring's deflection along the axis
    rigid = Machine(PROTOTYPE)
    rigid_data = rigid.model.createData()
    pin.forwardKinematics(rigid.model, rigid_data, np.zeros(rigid.model.nq))
    for leg in "xyz":
        axis = rigid_data.oMi[rigid.model.getJointId(f"{leg}_actuator")].rotation[:, 0]
        spring = float(loaded.spring_deflections[f"{leg}_actuator_spring"][0] - unloaded.spring_deflections[f"{leg}_actuator_spring"][0])
        assert abs(spring) > 1e-9
        moved = visual(transforms, "mechanism", f"{leg}_carriage_0")[:3, 3] - visual(transforms, "ghost", f"{leg}_carriage_0")[:3, 3]
        np.testing.assert_allclose(moved, k * spring * axis, atol=1e-12)
    ghost = [p for p in transforms if "/orthoglide/ghost/visuals/" in p]
    mechanism = [p for p in transforms if "/orthoglide/mechanism/visuals/" in p]
    assert len(ghost) == len(mechanism) > 20


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_view_wrench_html_page(capsys, tmp_path):
    page = tmp_path / "loaded.html"
    code, out, err = run(capsys, "view", "--html", page, "--posture", "XMax", "--wrench", "0,0,-50,0,0,0", "--exaggerate", 2000)
    assert code == 0, err
    assert "elastic closure" in out and "deflections x2000" in out
    html = page.read_text()
    assert "deflections x2000" in html and "unloaded mechanism" in html


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (("--wrench", "1,2,3"), "6 components"),
        (("--wrench", "1,2,3,4,5,nan"), "finite"),
        (("--wrench", "1,2,x,4,5,6"), "not a comma list"),
        (("--wrench", "0,0,-10,0,0,0", "--exaggerate", "0"), "must be positive"),
        (("--wrench", "0,0,-10,0,0,0", "--exaggerate", "nan"), "must be positive"),
        (("--wrench", "0,0,-10,0,0,0", "--closure", "rigid"), "use the elastic closure"),
        (("--gravity", "--param", "drho_x"), "not with a parameter"),
        (("--gravity", "--animate"), "not with a parameter or the animation"),
    ],
)
def test_bad_loads_are_one_line(capsys, tmp_path, flags, message):
    page = tmp_path / "never.html"
    code, out, err = run(capsys, "view", "--html", page, *flags)
    assert code == 1 and out == ""
    assert len(err.strip().splitlines()) == 1 and message in err
    assert not page.exists()


def test_an_exaggerated_error_beyond_small_deflections_is_drawn_rigid_and_said(server):
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="XMax", parameter="bar_diff_x", exaggerate=5.0)
    assert "deformed mechanism (rigid closure: the elastostatic model cannot assemble it" in info.arrow_caption
    server.vis.delete()
    info = viewer.build_scene(server.vis, PROTOTYPE, posture="XMax", parameter="bar_diff_x", exaggerate=0.5)
    assert "deformed mechanism (elastic closure): bar_diff_x + 0.5 mm" in info.arrow_caption


def test_sensitivity_arrows_are_the_closures_jacobian(server):
    """Each arrow's drawn length (twice its head-to-shaft centre distance) is scale x |d reading / d parameter|
    of the closure's own model: elastic by default, rigid on request; they differ for a tilt out of the leg's plane."""
    from orthoglide_pin.machine.gauges import READINGS
    from orthoglide_pin.study.elastic_sensitivity import ElasticReadingSensitivity
    from orthoglide_pin.study.sensitivity import ReadingSensitivity

    per_deg = 1e3 * math.pi / 180  # m/rad -> mm/deg
    expected = {
        "elastic": ElasticReadingSensitivity(PROTOTYPE).jacobian(("axis_tilt_y_a",))[:, 0] * per_deg,
        "rigid": ReadingSensitivity(PROTOTYPE).jacobian(("axis_tilt_y_a",))[:, 0] * per_deg,
    }
    assert np.max(np.abs(expected["elastic"] - expected["rigid"])) > 1e-3  # mm/deg
    for closure, J in expected.items():
        server.vis.delete()
        info = viewer.build_scene(server.vis, PROTOTYPE, posture="Zero", parameter="axis_tilt_y_a", exaggerate=0.5, closure=closure)
        assert f"({closure} closure's sensitivity)" in info.arrow_caption
        assert info.arrow_scale == pytest.approx(viewer.ARROW_MAX / np.max(np.abs(J)), rel=1e-9)
        for k, name in enumerate(READINGS):
            shaft = info.nodes.get(f"orthoglide/extras/sensitivity/{name}/shaft")
            head = info.nodes.get(f"orthoglide/extras/sensitivity/{name}/head")
            if shaft is None:
                assert abs(J[k]) * info.arrow_scale < 1e-6
                continue
            length = 2.0 * np.linalg.norm(head[:3, 3] - shaft[:3, 3])
            assert length == pytest.approx(info.arrow_scale * abs(J[k]), abs=1e-12)
