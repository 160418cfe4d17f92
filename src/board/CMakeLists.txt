vtb_module(board
  SOURCES board.cpp component.cpp frames.cpp graph.cpp param.cpp port.cpp registry.cpp scenario.cpp scheduler.cpp types.cpp yaml_input.cpp
          util_components.cpp
  DEPS vtb::core nlohmann_json::nlohmann_json yaml-cpp fmt::fmt)

vtb_unit_test(board_test
  SOURCES test/port_test.cpp test/param_test.cpp test/scenario_test.cpp test/scenario_limits_test.cpp test/board_test.cpp
          test/scheduler_test.cpp test/graph_test.cpp test/frames_test.cpp
  DEPS vtb::board)
