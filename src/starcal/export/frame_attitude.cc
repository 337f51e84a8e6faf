#include "starcal/export/frame_attitude.h"

#include <cmath>
#include <fmt/format.h>

#include "starcal/core/csv.h"
#include "starcal/core/error.h"
#include "starcal/export/fits_sip_export.h"

namespace starcal::exports {

FrameAttitude ReadFrameAttitude(const std::string& frames_csv, const std::string& frame_id) {
  const CsvTable t = CsvTable::Read(frames_csv);
  const size_t c_id = t.Column("frame_id");
  size_t row = t.num_rows();
  if (frame_id.empty()) {
    if (t.num_rows() != 1)
      throw InputError(frames_csv, fmt::format("{} frames; choose one with --frame-id", t.num_rows()));
    row = 0;
  } else {
    for (size_t r = 0; r < t.num_rows(); ++r)
      if (t.Field(r, c_id) == frame_id) row = r;
    if (row == t.num_rows()) throw InputError(frames_csv, "no frame with frame_id '" + frame_id + "'");
  }
  FrameAttitude a;
  a.frame_id = t.Field(row, c_id);
  a.time_utc = t.HasColumn("time_utc") ? t.Field(row, t.Column("time_utc")) : "";
  const std::string where = frames_csv + ":" + std::to_string(t.LineOf(row));
  const auto check_card = [&](const char* column, const std::string& value) {
    if (!FitsStringValueFits(value))
      throw InputError(where, std::string(column) + " is not printable ASCII of at most 68 characters (a FITS header card)");
  };
  check_card("frame_id", a.frame_id);
  check_card("time_utc", a.time_utc);
  const Eigen::Quaterniond q(t.Number(row, t.Column("qw")), t.Number(row, t.Column("qx")),
                             t.Number(row, t.Column("qy")), t.Number(row, t.Column("qz")));
  if (std::abs(q.norm() - 1.0) > 1e-6)
    throw InputError(where, "qw, qx, qy, qz is not a unit quaternion");
  a.cam_from_icrs = q.normalized();
  return a;
}

}  // namespace starcal::exports
