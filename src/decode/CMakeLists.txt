guidepath_library(decode
  SOURCES glyph_detect.cc tape_chain.cc window_match.cc decoder.cc
  PUBLIC guidepath_gen opencv_core
  PRIVATE opencv_imgproc opencv_calib3d)
