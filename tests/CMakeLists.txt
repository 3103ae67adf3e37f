find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per library folder; each test is registered with ctest.
function(guidepath_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${GUIDEPATH_WARNINGS})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  # Every test may include tests/ helpers by path and read the examples.
  target_compile_definitions(${name} PRIVATE GUIDEPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

guidepath_test(common_test
  SOURCES common/gf2_test.cc common/factor_test.cc common/primitive_test.cc
          common/msequence_test.cc common/window_index_test.cc common/window_text_test.cc common/window_profile_test.cc
          common/rectangle_test.cc common/homography_test.cc common/format_test.cc
  LIBS guidepath_common opencv_calib3d
  LABELS unit)

add_subdirectory(cli)

# Install + find_package(guidepath) consumer (skipped under sanitizers: the
# consumer would need the same flags).
if(NOT GUIDEPATH_SANITIZE)
  add_test(NAME install.find_package_consumer COMMAND ${CMAKE_COMMAND}
    -DBUILD=${CMAKE_BINARY_DIR} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer.work -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  set_tests_properties(install.find_package_consumer PROPERTIES LABELS "install")
endif()

guidepath_test(gen_test
  SOURCES gen/route_geometry_test.cc gen/layout_test.cc gen/milestones_test.cc gen/tape_pdf_test.cc
  LIBS guidepath_gen
  LABELS unit)

guidepath_test(render_test
  SOURCES render/camera_test.cc render/render_test.cc
  LIBS guidepath_render opencv_calib3d
  LABELS unit)

# Black-box suites over rendered scenes (conditions in tests/blackbox/conditions.json).
add_library(guidepath_blackbox STATIC blackbox/suite.cc blackbox/rect_suite.cc blackbox/profile_suite.cc)
target_include_directories(guidepath_blackbox PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(guidepath_blackbox PUBLIC guidepath_decode guidepath_render)

guidepath_test(decode_test
  SOURCES decode/decode_test.cc
  LIBS guidepath_decode guidepath_render guidepath_blackbox
  LABELS unit)

guidepath_test(thesis_test
  SOURCES decode/thesis_test.cc
  LIBS guidepath_decode guidepath_render opencv_calib3d
  LABELS unit)

# Views of tapes made from the SPEC alone (own sequence, glyphs, camera and
# layout file; nothing of gen's or render's drawing).
guidepath_test(spec_view_test
  SOURCES blackbox/spec_view_test.cc
  LIBS guidepath_decode
  LABELS blackbox)

# Black-box suites over rendered scenes: blackbox_test below.
guidepath_test(blackbox_test
  SOURCES blackbox/blackbox_test.cc
  LIBS guidepath_blackbox
  LABELS blackbox)

guidepath_test(verify_test
  SOURCES verify/verify_test.cc
  LIBS guidepath_verify guidepath_render
  LABELS unit)

# verify end to end: simulated drives over faulty and correct installations
# (black box), and report.html in headless Chromium.
add_test(NAME blackbox.verify_drives COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verify/verify_blackbox.sh
         $<TARGET_FILE:guidepath> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/verify_blackbox.work)
set_tests_properties(blackbox.verify_drives PROPERTIES LABELS "blackbox" TIMEOUT 900)
add_test(NAME cli.verify_report_html COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verify/report_html.sh
         $<TARGET_FILE:guidepath> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/verify_html.work)
set_tests_properties(cli.verify_report_html PROPERTIES LABELS "cli" TIMEOUT 300)

# gen's tape.pdf rasterised, cut into its strips, laid and seen by the
# example cameras (pdftoppm from poppler-utils).
guidepath_test(printed_tape_test
  SOURCES blackbox/printed_tape_test.cc
  LIBS guidepath_decode guidepath_render guidepath_gen
  LABELS blackbox)
