add_library(guidepath_render
  floor_shape.cc
  view_geometry.cc
  render_view.cc
  track_pose.cc
  truth.cc
  simulate.cc
  plan.cc
)
add_library(guidepath::render ALIAS guidepath_render)
set_target_properties(guidepath_render PROPERTIES EXPORT_NAME render OUTPUT_NAME guidepath_render)
target_include_directories(guidepath_render PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(guidepath_render PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(guidepath_render PUBLIC guidepath_gen opencv_core opencv_imgproc PRIVATE opencv_imgcodecs opencv_videoio)
install(TARGETS guidepath_render EXPORT guidepathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/render FILES_MATCHING PATTERN "*.h")
