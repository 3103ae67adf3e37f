guidepath_library(render
  SOURCES floor_shape.cc view_geometry.cc render_view.cc installation.cc track_pose.cc truth.cc simulate.cc plan.cc rect_sim.cc
  PUBLIC guidepath_gen opencv_core opencv_imgproc
  PRIVATE opencv_imgcodecs opencv_videoio)
