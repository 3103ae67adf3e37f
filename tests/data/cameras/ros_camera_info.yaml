image_width: 1280
image_height: 720
camera_name: agv_front
camera_matrix:
  rows: 3
  cols: 3
  data: [905.5, 0.0, 641.25, 0.0, 903.75, 358.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.21, 0.045, 0.0012, -0.0008, 0.002]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [905.5, 0.0, 641.25, 0.0, 0.0, 903.75, 358.5, 0.0, 0.0, 0.0, 1.0, 0.0]
