// FrameStatus <-> the text frames.csv and the run cache carry (docs/architecture.md).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "starcal/calibrate/frame_status.h"

namespace starcal::calibrate {
namespace {

TEST(FrameStatus, NamesAreTheDocumentedOnesAndRoundTrip) {
  const std::pair<FrameStatus, std::string> expected[] = {{FrameStatus::kOk, "ok"},
                                                          {FrameStatus::kRejected, "rejected"},
                                                          {FrameStatus::kUnidentified, "unidentified"},
                                                          {FrameStatus::kUnusable, "unusable"},
                                                          {FrameStatus::kUnreadable, "unreadable"}};
  std::set<std::string> seen;
  for (const auto& [status, name] : expected) {
    EXPECT_EQ(FrameStatusName(status), name);
    const auto back = FrameStatusFromName(name);
    ASSERT_TRUE(back.has_value()) << name;
    EXPECT_EQ(*back, status) << name;
    seen.insert(FrameStatusName(status));
  }
  EXPECT_EQ(seen.size(), 5u);
}

TEST(FrameStatus, OtherTextIsNoStatus) {
  EXPECT_FALSE(FrameStatusFromName("OK").has_value());
  EXPECT_FALSE(FrameStatusFromName("").has_value());
  EXPECT_FALSE(FrameStatusFromName("unknown").has_value());
}

}  // namespace
}  // namespace starcal::calibrate
