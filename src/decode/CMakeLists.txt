add_library(guidepath_decode
  glyph_detect.cc
  tape_chain.cc
  window_match.cc
  decoder.cc
)
add_library(guidepath::decode ALIAS guidepath_decode)
set_target_properties(guidepath_decode PROPERTIES EXPORT_NAME decode OUTPUT_NAME guidepath_decode)
target_include_directories(guidepath_decode PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(guidepath_decode PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(guidepath_decode PUBLIC guidepath_gen opencv_core PRIVATE opencv_imgproc opencv_calib3d)
install(TARGETS guidepath_decode EXPORT guidepathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/decode FILES_MATCHING PATTERN "*.h")
