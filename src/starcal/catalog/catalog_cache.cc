#include "starcal/catalog/catalog_cache.h"

#include <fmt/format.h>

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace starcal::catalog {

namespace {

constexpr char kMagic[8] = {'S', 'C', 'A', 'L', 'C', 'A', 'T', '\n'};
constexpr uint32_t kCacheVersion = 1;

uint64_t Fnv1a64(const char* data, size_t size) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

// Little helpers writing / reading host-order scalars and length-prefixed strings.
class ByteWriter {
 public:
  template <typename T>
  void Put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void PutString(const std::string& s) {
    Put<uint64_t>(s.size());
    bytes_.append(s);
  }
  void PutRaw(const void* data, size_t size) {
    bytes_.append(static_cast<const char*>(data), size);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  ByteReader(const char* data, size_t size) : data_(data), size_(size) {}
  template <typename T>
  bool Get(T* value) {
    if (size_ - offset_ < sizeof(T)) return false;
    std::memcpy(value, data_ + offset_, sizeof(T));
    offset_ += sizeof(T);
    return true;
  }
  bool GetString(std::string* s) {
    uint64_t n = 0;
    if (!Get(&n) || size_ - offset_ < n) return false;
    s->assign(data_ + offset_, n);
    offset_ += n;
    return true;
  }
  bool GetRaw(void* out, size_t n) {
    if (size_ - offset_ < n) return false;
    std::memcpy(out, data_ + offset_, n);
    offset_ += n;
    return true;
  }
  size_t remaining() const { return size_ - offset_; }

 private:
  const char* data_;
  size_t size_;
  size_t offset_ = 0;
};

constexpr size_t kStarBytes = 4 + 7 * 8 + 2 * 4 + 1 + 1 + sizeof(CatalogStar::spectral_type) + 1;

}  // namespace

std::string Fnv1a64Hex(const std::string& bytes) {
  return fmt::format("{:016x}", Fnv1a64(bytes.data(), bytes.size()));
}

std::string CatalogCacheKey(const std::string& format, const std::vector<SourceFile>& files,
                            const CatalogOptions& options) {
  std::string text =
      fmt::format("starcal-catalog-cache v{} star{} {}", kCacheVersion, kStarBytes, format);
  for (const SourceFile& file : files) text += "|" + file.checksum;
  text += fmt::format("|mag<={:.17g}|unidentified={}|multiple={}", options.max_magnitude,
                      options.include_unidentified ? 1 : 0, options.include_multiple ? 1 : 0);
  return Fnv1a64Hex(text);
}

std::string CatalogCachePath(const std::string& cache_dir, const std::string& key) {
  std::string dir = cache_dir;
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + "catalog-" + key + ".bin";
}

std::string EncodeCatalogCache(const std::string& key, const std::vector<CatalogStar>& stars,
                               const CatalogSummary& summary) {
  ByteWriter w;
  w.PutRaw(kMagic, sizeof kMagic);
  w.Put<uint32_t>(kCacheVersion);
  w.PutString(key);
  w.PutString(summary.format);
  w.PutString(summary.source);
  w.Put<uint64_t>(summary.files.size());
  for (const SourceFile& file : summary.files) {
    w.PutString(file.path);
    w.PutString(file.checksum);
  }
  w.PutString(summary.identity);
  w.Put<double>(summary.max_magnitude);
  w.Put<uint8_t>(summary.include_unidentified);
  w.Put<uint8_t>(summary.include_multiple);
  for (uint64_t count : {summary.records_read, summary.kept, summary.skipped_malformed,
                         summary.skipped_no_astrometry, summary.skipped_fainter,
                         summary.skipped_unidentified, summary.skipped_multiple}) {
    w.Put<uint64_t>(count);
  }
  w.PutString(summary.first_malformed);
  w.Put<uint64_t>(summary.notes.size());
  for (const std::string& note : summary.notes) w.PutString(note);
  w.Put<uint64_t>(stars.size());
  for (const CatalogStar& s : stars) {
    w.Put<uint32_t>(s.id);
    for (double v : {s.ra_rad, s.dec_rad, s.epoch_jyear, s.pm_ra_cosdec_mas_yr, s.pm_dec_mas_yr,
                     s.parallax_mas, s.radial_velocity_km_s}) {
      w.Put<double>(v);
    }
    w.Put<float>(s.v_mag);
    w.Put<float>(s.b_v);
    w.Put<uint8_t>(s.has_b_v);
    w.Put<char>(s.spectral_class);
    w.PutRaw(s.spectral_type, sizeof s.spectral_type);
    w.Put<uint8_t>(s.multiple);
  }
  const uint64_t check = Fnv1a64(w.bytes().data(), w.bytes().size());
  w.Put<uint64_t>(check);
  return std::move(w.bytes());
}

bool DecodeCatalogCache(const std::string& bytes, const std::string& key,
                        std::vector<CatalogStar>* stars_out, CatalogSummary* summary_out) {
  if (bytes.size() < sizeof kMagic + 8) return false;
  const size_t payload = bytes.size() - 8;
  uint64_t stored_check = 0;
  std::memcpy(&stored_check, bytes.data() + payload, 8);
  ByteReader r(bytes.data(), payload);
  char magic[sizeof kMagic];
  uint32_t version = 0;
  std::string stored_key;
  if (!r.GetRaw(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0 ||
      !r.Get(&version) || version != kCacheVersion || !r.GetString(&stored_key) ||
      stored_key != key) {
    return false;
  }
  if (Fnv1a64(bytes.data(), payload) != stored_check) return false;
  CatalogSummary summary;
  uint64_t num_files = 0;
  if (!r.GetString(&summary.format) || !r.GetString(&summary.source) || !r.Get(&num_files) ||
      num_files > r.remaining()) {
    return false;
  }
  summary.files.resize(num_files);
  for (SourceFile& file : summary.files) {
    if (!r.GetString(&file.path) || !r.GetString(&file.checksum)) return false;
  }
  uint8_t unidentified = 0, multiple = 0;
  if (!r.GetString(&summary.identity) || !r.Get(&summary.max_magnitude) || !r.Get(&unidentified) ||
      !r.Get(&multiple)) {
    return false;
  }
  summary.include_unidentified = unidentified != 0;
  summary.include_multiple = multiple != 0;
  for (uint64_t* count : {&summary.records_read, &summary.kept, &summary.skipped_malformed,
                          &summary.skipped_no_astrometry, &summary.skipped_fainter,
                          &summary.skipped_unidentified, &summary.skipped_multiple}) {
    if (!r.Get(count)) return false;
  }
  uint64_t num_notes = 0;
  if (!r.GetString(&summary.first_malformed) || !r.Get(&num_notes) || num_notes > r.remaining()) {
    return false;
  }
  summary.notes.resize(num_notes);
  for (std::string& note : summary.notes) {
    if (!r.GetString(&note)) return false;
  }
  uint64_t num_stars = 0;
  // Divide first: a count whose product with kStarBytes wraps around 2^64 to the bytes left
  // would otherwise pass and allocate num_stars records.
  if (!r.Get(&num_stars) || num_stars != r.remaining() / kStarBytes || r.remaining() % kStarBytes != 0) return false;
  std::vector<CatalogStar> stars(num_stars);
  for (CatalogStar& s : stars) {
    uint8_t has_b_v = 0, is_multiple = 0;
    bool ok = r.Get(&s.id);
    for (double* v : {&s.ra_rad, &s.dec_rad, &s.epoch_jyear, &s.pm_ra_cosdec_mas_yr,
                      &s.pm_dec_mas_yr, &s.parallax_mas, &s.radial_velocity_km_s}) {
      ok = ok && r.Get(v);
    }
    ok = ok && r.Get(&s.v_mag) && r.Get(&s.b_v) && r.Get(&has_b_v) && r.Get(&s.spectral_class) &&
         r.GetRaw(s.spectral_type, sizeof s.spectral_type) && r.Get(&is_multiple);
    if (!ok) return false;
    s.spectral_type[sizeof s.spectral_type - 1] = '\0';
    s.has_b_v = has_b_v != 0;
    s.multiple = is_multiple != 0;
  }
  if (summary.kept != stars.size()) return false;
  *stars_out = std::move(stars);
  *summary_out = std::move(summary);
  return true;
}

}  // namespace starcal::catalog
