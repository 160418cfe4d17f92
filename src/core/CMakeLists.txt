vtb_module(core
  SOURCES base64.cpp error.cpp excerpt.cpp geodetic.cpp input_file.cpp output_path.cpp random.cpp suggest.cpp version.cpp xml_escape.cpp
  DEPS Eigen3::Eigen fmt::fmt)
target_compile_definitions(vtb_core PRIVATE VTB_VERSION_STRING="${PROJECT_VERSION}"
                                            VTB_GIT_REVISION_STRING="${VTB_GIT_REVISION}")

vtb_unit_test(core_test
  SOURCES test/base64_test.cpp test/fast_exp_test.cpp test/random_test.cpp test/suggest_test.cpp test/geometry_test.cpp
          test/xml_escape_test.cpp test/excerpt_test.cpp test/input_output_file_test.cpp
  DEPS vtb::core)
