find_package(CGAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(guidepath_gen
  route_geometry.cc
  path_file.cc
  path_build.cc
  layout.cc
  clearance.cc
  milestones.cc
  symbols_csv.cc
  tape_strips.cc
  tape_pdf.cc
  plant_drawing.cc
  overview_svg.cc
  gen_outputs.cc
)
add_library(guidepath::gen ALIAS guidepath_gen)
set_target_properties(guidepath_gen PROPERTIES EXPORT_NAME gen OUTPUT_NAME guidepath_gen)
target_include_directories(guidepath_gen PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(guidepath_gen PRIVATE ${GUIDEPATH_WARNINGS})
# CGAL and cairo stay private: only gen's .cc files include them.
target_link_libraries(guidepath_gen PUBLIC guidepath_common PRIVATE CGAL::CGAL PkgConfig::CAIRO)
install(TARGETS guidepath_gen EXPORT guidepathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ./ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gen FILES_MATCHING PATTERN "*.h")
