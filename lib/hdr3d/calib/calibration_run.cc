#include "hdr3d/calib/calibration_run.h"

namespace hdr3d::calib {

namespace {

VirtualCamera AsVirtualCamera(const std::string& name, const CameraModel& model,
                              const Pose& ref_from_camera) {
  VirtualCamera v;
  v.name = name;
  v.model = model;
  v.ref_from_camera = ref_from_camera;
  return v;
}

// The summary both a RigCalibration and a StereoCalibration carry.
template <typename Fit>
void CopySummary(const Fit& fit, Calibration* c) {
  c->rms_px = fit.rms_px;
  c->rig_rms_px = fit.rig_rms_px;
  c->corners = fit.corners;
  c->sigma0_px = fit.sigma0_px;
  c->gauge = fit.gauge;
  c->solver = fit.solver;
}

}  // namespace

Calibration Calibrate(const Checkerboard& board, const CalibrationInput& input, Method method,
                      const SolveOptions& options) {
  const std::vector<SensorImages>& sensors = input.sensors;
  Calibration c;
  c.method = method;
  if (input.rig) {
    RigObservations obs;
    obs.board = board;
    for (size_t i = 0; i < input.rig->cameras.size(); ++i) {
      RigCameraObservations cam;
      cam.name = input.rig->cameras[i].name;
      cam.depth = sensors[2 * i].observations;
      cam.colour = sensors[2 * i + 1].observations;
      obs.cameras.push_back(cam);
    }
    RigCalibration rig = CalibrateRig(obs, method, options);
    c.mode = "capture";
    c.rig = std::move(rig.rig);
    c.sensors = std::move(rig.sensors);
    c.extrinsics = std::move(rig.extrinsics);
    CopySummary(rig, &c);
  } else if (sensors.size() == 2) {
    StereoCalibration st = CalibrateStereo(board, sensors[0].observations, sensors[1].observations,
                                           method, options, "left", "right");
    c.mode = "stereo";
    c.cameras = {AsVirtualCamera("left", st.first.model, Pose::Identity()),
                 AsVirtualCamera("right", st.second.model, st.second_from_first.pose.Inverse())};
    c.sensors = {st.first, st.second};
    c.extrinsics = {st.second_from_first};
    CopySummary(st, &c);
    c.baseline_m = st.second_from_first.pose.translation.norm();
  } else {
    const SensorFit fit = CalibrateSingle(board, sensors[0].observations, method, options, "camera",
                                          &c.solver, &c.sigma0_px);
    c.mode = "images";
    c.cameras = {AsVirtualCamera("camera", fit.model, Pose::Identity())};
    c.sensors = {fit};
    c.rms_px = fit.rms_px;
    c.corners = fit.corners;
    c.gauge = "Each view's board pose is a free nuisance parameter. Skew is 0.";
  }
  return c;
}

}  // namespace hdr3d::calib
