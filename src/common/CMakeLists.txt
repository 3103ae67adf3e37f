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
)
add_library(guidepath::common ALIAS guidepath_common)
set_target_properties(guidepath_common PROPERTIES EXPORT_NAME common OUTPUT_NAME guidepath_common)
target_include_directories(guidepath_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(guidepath_common PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(guidepath_common PUBLIC nlohmann_json::nlohmann_json)
install(TARGETS guidepath_common EXPORT guidepathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/common FILES_MATCHING PATTERN "*.h")
