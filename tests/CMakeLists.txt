# Integration and end-to-end tests (unit tests live beside their code in src/<module>/test/).

vtb_unit_test(cli_test SOURCES cli/cli_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(cli_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(cli_test vtb)
