#pragma once

#include <string_view>

namespace vtb {

/// The release version ("0.1.0").
[[nodiscard]] std::string_view version();
/// The git revision the binary was configured from ("unknown" outside a checkout).
[[nodiscard]] std::string_view git_revision();

}  // namespace vtb
