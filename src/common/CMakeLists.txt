add_library(guidepath_common
  error.cc
  gf2.cc
  factor.cc
  primitive.cc
  msequence.cc
  window_index.cc
  window_text.cc
  atomic_file.cc
  json_file.cc
  templates.cc
  camera.cc
  ${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
)
file(GLOB GUIDEPATH_TEMPLATE_FILES ${PROJECT_SOURCE_DIR}/templates/*.json)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/templates -DOUT=${CMAKE_CURRENT_BINARY_DIR}/templates_embedded.cc
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_templates.cmake
  DEPENDS ${GUIDEPATH_TEMPLATE_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_templates.cmake
  COMMENT "Embedding templates/")
add_library(guidepath::common ALIAS guidepath_common)
set_target_properties(guidepath_common PROPERTIES EXPORT_NAME common OUTPUT_NAME guidepath_common)
target_include_directories(guidepath_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(guidepath_common PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(guidepath_common PUBLIC nlohmann_json::nlohmann_json PRIVATE opencv_core)
install(TARGETS guidepath_common EXPORT guidepathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/common FILES_MATCHING PATTERN "*.h")
