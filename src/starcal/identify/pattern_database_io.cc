// Binary cache file of a PatternDatabase (little-endian host layout; the file is a cache,
// rebuilt by `starcal catalog build`, not an exchange format). The file ends with the XXH3
// checksum of everything before it ("xxh3_64:<16 hex>"): a damaged file is refused.
#include <cmath>
#include <cstring>
#include <type_traits>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/identify/pattern_database.h"

namespace starcal::identify {
namespace {

constexpr char kMagic[8] = {'S', 'C', 'L', 'I', 'S', 'D', 'B', '1'};
constexpr uint32_t kFormatVersion = 2;
constexpr size_t kChecksumChars = 24;  // "xxh3_64:" + 16 hex

template <typename T>
void Put(std::string* out, const T& value) {
  static_assert(std::is_trivially_copyable<T>::value, "raw copy");
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& path, const std::string& bytes) : path_(path), bytes_(bytes) {}
  template <typename T>
  T Get() {
    T value;
    if (pos_ + sizeof(T) > bytes_.size()) throw InputError(path_, "truncated pattern database");
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  uint64_t GetCount(uint64_t item_bytes) {
    const uint64_t n = Get<uint64_t>();
    if (n > (bytes_.size() - pos_) / item_bytes) throw InputError(path_, "bad element count");
    return n;
  }
  bool AtEnd() const { return pos_ == bytes_.size(); }

 private:
  const std::string& path_;
  const std::string& bytes_;
  size_t pos_ = 0;
};

}  // namespace

void PatternDatabase::Save(const std::string& path) const {
  std::string out;
  out.reserve(64 + stars_.size() * 40 + patterns_.size() * sizeof(Pattern));
  out.append(kMagic, sizeof(kMagic));
  Put(&out, kFormatVersion);
  Put(&out, options_.pattern_fov_deg);
  Put(&out, options_.max_magnitude);
  Put(&out, static_cast<int32_t>(options_.pattern_stars_per_field));
  Put(&out, options_.lattice_spacing_fraction);
  Put(&out, options_.min_separation_deg);
  Put(&out, options_.ratio_bin_width);
  Put(&out, options_.epoch_jyear);
  Put(&out, static_cast<uint64_t>(stars_.size()));
  for (const PatternStar& s : stars_) {
    Put(&out, s.icrs_unit.x());
    Put(&out, s.icrs_unit.y());
    Put(&out, s.icrs_unit.z());
    Put(&out, s.v_mag);
    Put(&out, s.catalog_id);
    Put(&out, s.catalog_index);
    Put(&out, static_cast<uint8_t>(s.pattern_eligible));
  }
  Put(&out, static_cast<uint64_t>(patterns_.size()));
  for (const Pattern& p : patterns_) {
    for (uint32_t s : p.stars) Put(&out, s);
    for (uint16_t r : p.ratios) Put(&out, r);
    Put(&out, p.max_edge_rad);
    Put(&out, p.key);
  }
  out += BytesChecksum(out);
  WriteFileAtomic(path, out);
}

PatternDatabase PatternDatabase::Load(const std::string& path) {
  std::string bytes = ReadFile(path);
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw InputError(path, "not a starcal pattern database (bad magic)");
  if (bytes.size() < sizeof(kMagic) + sizeof(uint32_t) + kChecksumChars)
    throw InputError(path, "truncated pattern database");
  {
    uint32_t version = 0;
    std::memcpy(&version, bytes.data() + sizeof(kMagic), sizeof(version));
    if (version != kFormatVersion)
      throw InputError(path, "pattern database format version " + std::to_string(version) +
                                 ", expected " + std::to_string(kFormatVersion) +
                                 " (rebuild with starcal catalog build)");
  }
  const std::string stored = bytes.substr(bytes.size() - kChecksumChars);
  bytes.resize(bytes.size() - kChecksumChars);
  if (stored != BytesChecksum(bytes))
    throw InputError(path, "pattern database checksum mismatch (damaged file)");
  Reader in(path, bytes);
  for (size_t i = 0; i < sizeof(kMagic); ++i) in.Get<char>();
  in.Get<uint32_t>();  // version, checked above
  PatternDatabase db;
  PatternDatabaseOptions& o = db.options_;
  o.pattern_fov_deg = in.Get<double>();
  o.max_magnitude = in.Get<double>();
  o.pattern_stars_per_field = in.Get<int32_t>();
  o.lattice_spacing_fraction = in.Get<double>();
  o.min_separation_deg = in.Get<double>();
  o.ratio_bin_width = in.Get<double>();
  o.epoch_jyear = in.Get<double>();
  std::string why;
  if (!o.IsValid(&why)) throw InputError(path, "bad stored options: " + why);
  const uint64_t n_stars = in.GetCount(3 * 8 + 4 + 4 + 4 + 1);
  db.stars_.resize(n_stars);
  for (PatternStar& s : db.stars_) {
    const double x = in.Get<double>(), y = in.Get<double>(), z = in.Get<double>();
    s.icrs_unit = Eigen::Vector3d(x, y, z);
    // Save writes unit vectors; anything else (NaN, 0, 1e300) would poison the sky index.
    if (!s.icrs_unit.allFinite() || std::abs(s.icrs_unit.norm() - 1.0) > 1e-6)
      throw InputError(path, "star " + std::to_string(&s - db.stars_.data()) + ": direction is not a unit vector");
    s.v_mag = in.Get<float>();
    s.catalog_id = in.Get<uint32_t>();
    s.catalog_index = in.Get<uint32_t>();
    s.pattern_eligible = in.Get<uint8_t>() != 0;
  }
  const uint64_t n_patterns = in.GetCount(4 * 4 + 5 * 2 + 4 + 8);
  db.patterns_.resize(n_patterns);
  for (Pattern& p : db.patterns_) {
    for (uint32_t& s : p.stars) {
      s = in.Get<uint32_t>();
      if (s >= n_stars) throw InputError(path, "pattern refers to a missing star");
    }
    for (uint16_t& r : p.ratios) r = in.Get<uint16_t>();
    p.max_edge_rad = in.Get<float>();
    p.key = in.Get<uint64_t>();
  }
  if (!in.AtEnd()) throw InputError(path, "trailing bytes after the pattern database");
  db.BuildTableAndIndex();
  return db;
}

}  // namespace starcal::identify
