guidepath_library(decode
  SOURCES glyph_detect.cc corner_refine.cc blur_measure.cc pose_refine.cc lens_estimate.cc tape_chain.cc chain_fill.cc tape_arc.cc far_piece.cc cell_match.cc chain_join.cc tape_context.cc window_match.cc decoder.cc stage_pictures.cc
          thesis_threshold.cc thesis_contour.cc thesis_polygon.cc thesis_corners.cc thesis_recognize.cc thesis_pose.cc thesis_order.cc thesis_pipeline.cc track_profile.cc rect_detect.cc rect_reader.cc self_calibrate.cc marker_pose.cc
  PUBLIC guidepath_gen opencv_core
  PRIVATE opencv_imgproc opencv_calib3d)
