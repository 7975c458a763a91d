# Written for ArmPose's tests from Kalibr's documented camchain format (Kalibr wiki,
# "Yaml formats"); the numbers are made up: a stereo pair 0.12 m apart, radtan distortion.
cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.2800, 0.0720, 0.0002, 0.00002]
  distortion_model: radtan
  intrinsics: [460.0, 459.0, 370.0, 250.0]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.999853503772, -0.002033896126, -0.016995124617, -0.12]
  - [0.001965897877, 0.999990000257, -0.004016793565, 0.0005]
  - [0.017003124411, 0.003982794441, 0.999847503927, -0.001]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.2810, 0.0730, -0.0001, -0.00003]
  distortion_model: radtan
  intrinsics: [458.0, 457.5, 380.0, 255.0]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
