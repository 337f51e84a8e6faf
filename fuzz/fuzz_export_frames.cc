// libFuzzer target for `starcal export --format fits-sip`'s frames.csv reader
// (export::ReadFrameAttitude) and the header cards it fills from the row read, as
// tools/starcal/run_export.cc does: FRAMEID = the frame_id, DATE-OBS = time_utc up to its 'Z',
// written by exports::FitsSipHeader (with a WCS computed once for a fixed camera and attitude;
// the WCS itself depends on the calibration, which fuzz_calibration_json covers).
//
// Input layout (text): one line with the --frame-id ("" = none, the one-frame case), then the
// frames.csv text:
//   f002
//   frame_id,time_utc,qw,qx,qy,qz
//   f001,...
//
// Contract: every failure is a starcal::Error with a non-empty message; a frame that reads has
// the requested frame_id and a finite unit quaternion; its header (file and text form) is
// made of 80-character printable-ASCII cards, each string value closed by its quote.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <string>

#include "fuzz_support.h"
#include "starcal/camera/camera_model.h"
#include "starcal/core/error.h"
#include "starcal/export/fits_sip_export.h"
#include "starcal/export/frame_attitude.h"

namespace {

using namespace starcal;

void CheckMessage(const Error& e) {
  if (e.what()[0] == '\0') std::abort();
}

// A FITS string value from column 11 of a card: "'", characters with '' for a quote, "'".
bool StringValueCloses(const std::string& card) {
  if (card.size() < 11 || card[10] != '\'') return false;
  for (size_t k = 11; k < card.size(); ++k) {
    if (card[k] != '\'') continue;
    if (k + 1 < card.size() && card[k + 1] == '\'') ++k;
    else return true;
  }
  return false;
}

void CheckHeader(const std::string& text, bool newline_separated) {
  const size_t step = newline_separated ? 81 : 80;
  if (text.size() % step != 0) std::abort();
  for (size_t at = 0; at < text.size(); at += step) {
    const std::string card = text.substr(at, 80);
    if (newline_separated && text[at + 80] != '\n') std::abort();
    for (char c : card)
      if (c < 0x20 || c > 0x7e) std::abort();
    if ((card.rfind("FRAMEID ", 0) == 0 || card.rfind("DATE-OBS", 0) == 0) && !StringValueCloses(card)) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = fuzz::ScratchPath(".frames.csv");
  static const exports::SipWcs wcs = exports::ComputeSipWcs(
      camera::CameraModel::BrownConrady({1024, 768, 6.9}, 35.0, {0.02, -0.01}, {-1.1e-3, 2e-4, 0.0, 1.5e-5, -1e-5}),
      Eigen::Quaterniond(0.9, 0.1, -0.2, 0.3).normalized(), exports::FitsSipOptions());
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t newline = input.find('\n');
  if (newline == std::string::npos) return 0;
  const std::string frame_id = input.substr(0, newline);
  const std::string csv = input.substr(newline + 1);
  if (!fuzz::WriteInput(path, reinterpret_cast<const uint8_t*>(csv.data()), csv.size())) return 0;
  try {
    const exports::FrameAttitude frame = exports::ReadFrameAttitude(path, frame_id);
    if (!frame_id.empty() && frame.frame_id != frame_id) std::abort();
    if (!frame.cam_from_icrs.coeffs().allFinite() || std::abs(frame.cam_from_icrs.norm() - 1.0) > 1e-12) std::abort();
    std::map<std::string, std::string> keywords{{"FRAMEID", frame.frame_id}};
    if (!frame.time_utc.empty()) keywords["DATE-OBS"] = frame.time_utc.substr(0, frame.time_utc.find_first_of("Zz"));
    for (bool newline_separated : {true, false}) CheckHeader(exports::FitsSipHeader(wcs, keywords, newline_separated), newline_separated);
  } catch (const Error& e) {
    CheckMessage(e);
  }
  return 0;
}
