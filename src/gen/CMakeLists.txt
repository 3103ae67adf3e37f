find_package(CGAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# CGAL and cairo stay private: only gen's .cc files include them.
guidepath_library(gen
  SOURCES route_geometry.cc path_file.cc path_build.cc layout.cc clearance.cc milestones.cc symbols_csv.cc
          tape_strips.cc tape_pdf.cc marker_pdf.cc plant_drawing.cc overview_svg.cc gen_outputs.cc
  PUBLIC guidepath_common
  PRIVATE CGAL::CGAL PkgConfig::CAIRO)
