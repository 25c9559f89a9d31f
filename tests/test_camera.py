import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.models.scene import build_spec, load_scene, reset_home
from isot_cli.perception.camera import (
    DepthCamera,
    camera_pose,
    deproject,
    depth_image_points,
    intrinsics,
    project,
    to_base,
    to_camera,
)


def test_project_then_deproject_round_trip(rng):
    model = load_scene("bolt_nut").model
    data = mujoco.MjData(model)
    reset_home(model, data)
    for camera in (C.TRACKING_CAMERA, C.DETECTION_CAMERA):
        cam = model.cam(camera).id
        k, pose = intrinsics(model, cam), camera_pose(data, cam)
        points = to_base(pose, rng.uniform([-0.2, -0.2, 0.3], [0.2, 0.2, 1.5], (50, 3)))
        optical = to_camera(pose, points)
        back = to_base(pose, deproject(k, project(k, optical), optical[:, 2]))
        assert np.abs(back - points).max() < 1e-6


def test_projection_matches_mujoco_camprojection_sensor():
    spec = build_spec("workcell")
    spec.worldbody.add_site(name="probe", pos=[0.5, 0.4, 0.3])
    spec.add_sensor(
        name="probe_pixel",
        type=mujoco.mjtSensor.mjSENS_CAMPROJECTION,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="probe",
        reftype=mujoco.mjtObj.mjOBJ_CAMERA,
        refname=C.TRACKING_CAMERA,
    )
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = model.cam(C.TRACKING_CAMERA).id
    pixel = project(intrinsics(model, cam), to_camera(camera_pose(data, cam), data.site_xpos[model.site("probe").id]))
    assert np.allclose(pixel[0], data.sensor("probe_pixel").data, atol=1e-9)


def test_rendered_depth_is_the_distance_along_the_optical_axis():
    spec = build_spec("workcell")
    cam = spec.worldbody.add_camera(name="down", pos=[0.216, 0.162, 0.4], quat=[1, 0, 0, 0], fovy=58)
    cam.resolution = [64, 48]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = DepthCamera(model, "down")
    depth = camera.render(data)
    camera.close()
    points = to_base(camera.pose(data), depth_image_points(camera.intrinsics, depth, 2.0))
    assert np.abs(points[:, 2]).max() < 2e-3  # the table top lies at z = 0


def test_depth_render_without_multisampling_or_shadow_map_reads_the_full_render_depth():
    scene = load_scene("bolt_nut")
    model, data = scene.model, mujoco.MjData(scene.model)
    reset_home(model, data)
    mujoco.mj_forward(model, data)
    camera = DepthCamera(model, C.DETECTION_CAMERA)
    depth = camera.render(data)
    camera.close()
    assert (model.vis.quality.offsamples, model.vis.quality.shadowsize) == (4, 4096)  # the model's own, as it was
    k = intrinsics(model, model.cam(C.DETECTION_CAMERA).id)
    with mujoco.Renderer(model, k.height, k.width) as multisampled:
        multisampled.enable_depth_rendering()
        multisampled.update_scene(data, camera=C.DETECTION_CAMERA, scene_option=camera.scene_option)
        reference = multisampled.render()
    assert np.ptp(depth[np.isfinite(depth) & (depth < 5)]) > 0.05  # edges in view
    np.testing.assert_array_equal(depth, reference)
