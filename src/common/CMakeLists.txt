file(GLOB GUIDEPATH_TEMPLATE_FILES ${PROJECT_SOURCE_DIR}/templates/*.json)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/templates -DOUT=${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_templates.cmake
  DEPENDS ${GUIDEPATH_TEMPLATE_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_templates.cmake
  COMMENT "Embedding templates/")

guidepath_library(common
  SOURCES error.cc gf2.cc factor.cc primitive.cc msequence.cc window_index.cc window_text.cc
          atomic_file.cc json_file.cc templates.cc camera.cc window_profile.cc homography.cc
          line_camera.cc clc_centered.cc clc_proxy.cc rect_vanishing.cc rect_known_focal.cc rect_quad.cc rect_uncertainty.cc rect_scene.cc ${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
  PUBLIC nlohmann_json::nlohmann_json
  PUBLIC opencv_core
  PRIVATE opencv_calib3d)
