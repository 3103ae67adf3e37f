# Black-box tests of the command line: outputs, exit codes, one-line messages.
foreach(script sequence_cli gen_cli render_cli decode_cli verify_cli rect_cli)
  add_test(NAME cli.${script} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh
           $<TARGET_FILE:guidepath> ${CMAKE_CURRENT_BINARY_DIR}/${script}.work)
  set_tests_properties(cli.${script} PROPERTIES LABELS "cli")
endforeach()
