guidepath_library(verify
  SOURCES observe_cells.cc find_defects.cc report_json.cc report_html.cc
  PUBLIC guidepath_decode guidepath_render opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d)
