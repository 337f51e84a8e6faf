// export::ReadFrameAttitude, the frames.csv reader of `starcal export --format fits-sip`, on
// hand-written files: the row chosen, its normalised quaternion, and the one-line errors.
#include "starcal/export/frame_attitude.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"

namespace starcal::exports {
namespace {

std::string WriteFrames(const std::string& name, const std::string& text) {
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/tests/export/frame_attitude";
  std::filesystem::create_directories(dir);
  WriteFileAtomic(dir + "/" + name, text);
  return dir + "/" + name;
}

const char kHeader[] = "frame_id,time_utc,qw,qx,qy,qz\n";

// The InputError's source of reading `path` for `frame_id`, "" when it reads.
std::string ErrorSource(const std::string& path, const std::string& frame_id) {
  try {
    ReadFrameAttitude(path, frame_id);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.source();
  }
  return "";
}

TEST(FrameAttitude, ChosenRowAndNormalisedQuaternion) {
  // 0.6^2 + 0.8^2 = 1: (0.6, 0, 0.8, 0) scaled by 1 + 4e-7 is within 1e-6 of unit.
  const std::string path = WriteFrames("two.csv", std::string(kHeader) +
                                                      "f1,2016-07-02T21:00:00Z,1,0,0,0\n"
                                                      "f2,2016-07-02T21:00:04Z,0.60000024,0,0.80000032,0\n");
  const FrameAttitude a = ReadFrameAttitude(path, "f2");
  EXPECT_EQ(a.frame_id, "f2");
  EXPECT_EQ(a.time_utc, "2016-07-02T21:00:04Z");
  EXPECT_NEAR(a.cam_from_icrs.w(), 0.6, 1e-15);
  EXPECT_NEAR(a.cam_from_icrs.y(), 0.8, 1e-15);
  EXPECT_EQ(ErrorSource(path, ""), path);      // two frames, none chosen
  EXPECT_EQ(ErrorSource(path, "f3"), path);    // no such frame
  const std::string one = WriteFrames("one.csv", "frame_id,qw,qx,qy,qz\nf9,0,0,0,1\n");
  EXPECT_EQ(ReadFrameAttitude(one, "").frame_id, "f9");
  EXPECT_EQ(ReadFrameAttitude(one, "").time_utc, "");  // no time_utc column
}

TEST(FrameAttitude, NonUnitQuaternionNamesTheLine) {
  const std::string path = WriteFrames("scaled.csv", std::string(kHeader) + "f1,t,1,0,0,0\nf2,t,0.5,0,0,0\n");
  EXPECT_EQ(ErrorSource(path, "f2"), path + ":3");
}

// fuzz_export_frames' finding: such a frame_id or time_utc made a FITS header whose FRAMEID /
// DATE-OBS card was cut before its closing quote or held bytes FITS forbids.
TEST(FrameAttitude, FrameIdOrTimeThatNoFitsCardHoldsIsRefused) {
  const std::string long_id(69, 'f');
  const std::string path = WriteFrames("cards.csv", std::string(kHeader) + long_id + ",t,1,0,0,0\n" +
                                                        "f\xc3\xa9,t,1,0,0,0\n" + "f3,2016\x01,1,0,0,0\n" +
                                                        std::string(68, 'g') + ",t,1,0,0,0\n");
  EXPECT_EQ(ErrorSource(path, long_id), path + ":2");
  EXPECT_EQ(ErrorSource(path, "f\xc3\xa9"), path + ":3");
  EXPECT_EQ(ErrorSource(path, "f3"), path + ":4");
  EXPECT_EQ(ErrorSource(path, std::string(68, 'g')), "");
}

}  // namespace
}  // namespace starcal::exports
