add_executable(guidepath
  main.cc
  cmd_sequence.cc
  cmd_gen.cc
  cmd_render.cc
  cmd_decode.cc
  cmd_verify.cc
  cmd_rect.cc
  inputs.cc
)
target_compile_options(guidepath PRIVATE ${GUIDEPATH_WARNINGS})
target_link_libraries(guidepath PRIVATE guidepath_common guidepath_gen guidepath_render guidepath_decode guidepath_verify opencv_imgcodecs opencv_videoio Threads::Threads CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS guidepath EXPORT guidepathTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
