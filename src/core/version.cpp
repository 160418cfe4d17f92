#include "vtb/core/version.hpp"

namespace vtb {

std::string_view version() { return VTB_VERSION_STRING; }
std::string_view git_revision() { return VTB_GIT_REVISION_STRING; }

}  // namespace vtb
