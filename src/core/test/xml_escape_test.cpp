#include "vtb/core/xml_escape.hpp"

#include <gtest/gtest.h>

namespace vtb {
namespace {

TEST(XmlEscape, EscapesMarkup) { EXPECT_EQ(xml_escape("a<b & \"c\">'"), "a&lt;b &amp; &quot;c&quot;&gt;&#39;"); }

}  // namespace
}  // namespace vtb
