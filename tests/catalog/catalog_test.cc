// Catalog::Load: selection rules, format detection, Stellarium default catalogue, the cache.
#include "starcal/catalog/catalog.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "starcal/catalog/catalog_cache.h"
#include "starcal/catalog/stellarium_reader.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"
#include "test_support.h"

namespace starcal::catalog {
namespace {

using namespace testing_support;

bool SameStar(const CatalogStar& a, const CatalogStar& b) {
  return a.id == b.id && a.ra_rad == b.ra_rad && a.dec_rad == b.dec_rad &&
         a.epoch_jyear == b.epoch_jyear && a.pm_ra_cosdec_mas_yr == b.pm_ra_cosdec_mas_yr &&
         a.pm_dec_mas_yr == b.pm_dec_mas_yr && a.parallax_mas == b.parallax_mas &&
         a.radial_velocity_km_s == b.radial_velocity_km_s && a.v_mag == b.v_mag && a.b_v == b.b_v &&
         a.has_b_v == b.has_b_v && a.spectral_class == b.spectral_class &&
         std::string(a.spectral_type) == b.spectral_type && a.multiple == b.multiple;
}

CatalogOptions NoCache(const std::string& path) {
  CatalogOptions options;
  options.path = path;
  options.use_cache = false;
  return options;
}

TEST(CatalogOptions, IsValidRejectsUnusableOptions) {
  CatalogOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.format = "tycho9";
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("tycho9"), std::string::npos);
  options.format = "hip_main";
  options.join_path = "x.dat";
  EXPECT_FALSE(options.IsValid(&error));
  options = CatalogOptions();
  options.max_magnitude = NAN;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THROW(Catalog::Load(options), OptionsError);
  EXPECT_THROW(Catalog::Load(NoCache("/nonexistent/catalogue.dat")), InputError);
}

TEST(Catalog, HipMainMagnitudeLimitAndMultiples) {
  if (!Exists(HipMainExtract())) GTEST_SKIP() << "no extract";
  CatalogOptions all = NoCache(HipMainExtract());
  all.max_magnitude = 99.0;
  all.include_multiple = true;
  const Catalog everything = Catalog::Load(all);
  EXPECT_EQ(everything.summary().format, "hip_main");  // detected from content
  EXPECT_EQ(everything.size(), 9928u);
  CatalogOptions bright = NoCache(HipMainExtract());
  bright.max_magnitude = 5.0;
  const Catalog selected = Catalog::Load(bright);
  size_t expected = 0;
  for (const auto& s : everything.stars()) expected += (s.v_mag <= 5.0f && !s.multiple);
  EXPECT_EQ(selected.size(), expected);
  EXPECT_GT(expected, 1000u);
  for (const auto& s : selected.stars()) {
    EXPECT_LE(s.v_mag, 5.0f);
    EXPECT_FALSE(s.multiple);
  }
  const CatalogSummary& sum = selected.summary();
  EXPECT_EQ(sum.kept + sum.skipped_fainter + sum.skipped_multiple + sum.skipped_unidentified,
            everything.size());
  // HIP 25 (Ncomp 2) is excluded by default, kept with include_multiple; Vega always kept.
  EXPECT_EQ(Catalog::Load(NoCache(HipMainExtract())).FindById(25), -1);
  const long index25 = everything.FindById(25);
  ASSERT_GE(index25, 0);
  EXPECT_EQ(everything.star(index25).id, 25u);
  EXPECT_GE(selected.FindById(91262), 0);
  const std::string info = DescribeCatalog(selected);
  EXPECT_NE(info.find("kept: " + std::to_string(selected.size())), std::string::npos) << info;
  EXPECT_NE(info.find("skipped multiple: " + std::to_string(sum.skipped_multiple)),
            std::string::npos);
}

TEST(Catalog, Hip2JoinThroughLoad) {
  if (!Exists(HipMainExtract()) || !Exists(Hip2Extract())) GTEST_SKIP() << "no extracts";
  CatalogOptions options = NoCache(Hip2Extract());
  options.join_path = HipMainExtract();
  options.include_multiple = true;
  const Catalog catalog = Catalog::Load(options);
  EXPECT_EQ(catalog.summary().format, "hip2");
  EXPECT_EQ(catalog.summary().files.size(), 2u);
  const long i25 = catalog.FindById(25);
  ASSERT_GE(i25, 0);
  EXPECT_FLOAT_EQ(catalog.star(i25).v_mag, 6.28f);
  // Without the join the identity differs (different files).
  CatalogOptions alone = NoCache(Hip2Extract());
  alone.include_multiple = true;
  EXPECT_NE(Catalog::Load(alone).identity(), catalog.identity());
  CatalogOptions wrong = NoCache(HipMainExtract());
  wrong.join_path = HipMainExtract();
  EXPECT_THROW(Catalog::Load(wrong), OptionsError);
}

#define SKIP_WITHOUT_STELLARIUM()                                        \
  if (!Exists(StellariumDir() + "/stars_0_0v0_8.cat")) {                 \
    GTEST_SKIP() << "Stellarium star files absent: " << StellariumDir(); \
  }

TEST(Catalog, StellariumDefaultSelection) {
  SKIP_WITHOUT_STELLARIUM();
  const RawCatalog raw = ReadStellariumFolder(StellariumDir());
  const Catalog catalog = Catalog::Load(NoCache(""));  // empty path: the default folder
  EXPECT_EQ(catalog.summary().format, "stellarium");
  std::set<uint32_t> ids;
  for (const auto& s : catalog.stars()) {
    ASSERT_NE(s.id, 0u);
    ASSERT_LE(s.v_mag, 9.0f);
    ASSERT_TRUE(ids.insert(s.id).second) << "repeated HIP " << s.id;
  }
  size_t expected = 0, unidentified = 0;
  for (const auto& s : raw.stars) {
    if (s.v_mag > 9.0f) continue;
    if (s.id == 0) {
      ++unidentified;
    } else if (!s.multiple) {
      ++expected;
    }
  }
  EXPECT_EQ(catalog.size(), expected);
  CatalogOptions with_unidentified = NoCache("");
  with_unidentified.include_unidentified = true;
  const Catalog wider = Catalog::Load(with_unidentified);
  EXPECT_EQ(wider.size(), expected + unidentified);
  EXPECT_EQ(wider.summary().skipped_unidentified, 0u);
  EXPECT_EQ(catalog.summary().skipped_unidentified, unidentified);
  EXPECT_GT(unidentified, 100u);
}

TEST(Catalog, StellariumStarFilePathMeansItsFolder) {
  SKIP_WITHOUT_STELLARIUM();
  const Catalog from_folder = Catalog::Load(NoCache(StellariumDir()));
  const Catalog from_file = Catalog::Load(NoCache(StellariumDir() + "/stars_1_0v0_8.cat"));
  EXPECT_EQ(from_file.identity(), from_folder.identity());
  EXPECT_EQ(from_file.size(), from_folder.size());
  EXPECT_EQ(from_file.summary().files.size(), 5u);
  CatalogOptions wrong = NoCache(StellariumDir());
  wrong.format = "hip_main";
  EXPECT_THROW(Catalog::Load(wrong), InputError);  // a folder is not a hip_main file
}

TEST(Catalog, StellariumFieldDensityMatchesTheNotes) {
  SKIP_WITHOUT_STELLARIUM();
  // The notes: a random 15 x 11 deg field holds a median of 314 HIP stars to V = 9.
  CatalogOptions options = NoCache("");
  options.include_multiple = true;
  const Catalog catalog = Catalog::Load(options);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> roll(0, 2 * kPi);
  const double half_x = std::tan(7.5 * kDegToRad), half_y = std::tan(5.5 * kDegToRad);
  const double radius = std::atan(std::hypot(half_x, half_y));
  std::vector<size_t> counts;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d b = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    Eigen::Vector3d e = Eigen::Vector3d::UnitZ().cross(b);
    if (e.norm() < 1e-6) continue;
    e.normalize();
    const Eigen::Vector3d n = b.cross(e);
    const double r = roll(rng);
    const Eigen::Vector3d x = std::cos(r) * e + std::sin(r) * n,
                          y = -std::sin(r) * e + std::cos(r) * n;
    size_t count = 0;
    for (uint32_t i : catalog.QueryCone(b, radius)) {
      const Eigen::Vector3d& u = catalog.unit_icrs(i);
      const double z = u.dot(b);
      if (z > 0 && std::fabs(u.dot(x) / z) <= half_x && std::fabs(u.dot(y) / z) <= half_y) ++count;
    }
    counts.push_back(count);
  }
  std::sort(counts.begin(), counts.end());
  const size_t median = counts[counts.size() / 2];
  const size_t p10 = counts[counts.size() / 10];
  std::printf("15 x 11 deg fields: median %zu, 10th percentile %zu HIP stars to V = 9\n", median,
              p10);
  EXPECT_NEAR(double(median), 314.0, 25.0);
  EXPECT_NEAR(double(p10), 252.0, 30.0);
}

TEST(Catalog, ConeQueryOnStellariumEqualsBruteForce) {
  SKIP_WITHOUT_STELLARIUM();
  const Catalog catalog = Catalog::Load(NoCache(""));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d c = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double radius = 8.0 * kDegToRad;
    std::vector<uint32_t> expected;
    for (size_t i = 0; i < catalog.size(); ++i) {
      if (catalog.unit_icrs(i).dot(c) >= std::cos(radius)) expected.push_back(uint32_t(i));
    }
    EXPECT_EQ(catalog.QueryCone(c, radius), expected);
  }
}

TEST(CatalogCache, RoundTripIsEqualAndDamagedCacheIsIgnored) {
  if (!Exists(HipMainExtract())) GTEST_SKIP() << "no extract";
  const std::string cache_dir = MakeTempDir() + "/cache";
  CatalogOptions options;
  options.path = HipMainExtract();
  options.cache_dir = cache_dir;
  options.max_magnitude = 6.0;
  const Catalog parsed = Catalog::Load(options);
  EXPECT_FALSE(parsed.loaded_from_cache());
  const Catalog cached = Catalog::Load(options);
  ASSERT_TRUE(cached.loaded_from_cache());
  ASSERT_EQ(cached.size(), parsed.size());
  for (size_t i = 0; i < parsed.size(); ++i)
    ASSERT_TRUE(SameStar(parsed.star(i), cached.star(i))) << i;
  EXPECT_EQ(cached.identity(), parsed.identity());
  EXPECT_EQ(cached.summary().skipped_fainter, parsed.summary().skipped_fainter);
  EXPECT_EQ(cached.summary().files.size(), 1u);
  EXPECT_EQ(cached.summary().files[0].checksum, parsed.summary().files[0].checksum);
  EXPECT_EQ(cached.QueryCone({1, 0, 0}, 0.2), parsed.QueryCone({1, 0, 0}, 0.2));

  // Other options: another cache entry, not the first one.
  CatalogOptions fainter = options;
  fainter.max_magnitude = 6.5;
  const Catalog other = Catalog::Load(fainter);
  EXPECT_FALSE(other.loaded_from_cache());
  EXPECT_GT(other.size(), parsed.size());

  // A damaged cache file is ignored (parsed again, then rewritten).
  const std::string key = CatalogCacheKey("hip_main", parsed.summary().files, options);
  const std::string path = CatalogCachePath(cache_dir, key);
  ASSERT_TRUE(Exists(path));
  std::string bytes = ReadBytes(path);
  bytes[bytes.size() / 2] ^= 0x40;
  WriteBytes(path, bytes);
  const Catalog reparsed = Catalog::Load(options);
  EXPECT_FALSE(reparsed.loaded_from_cache());
  EXPECT_EQ(reparsed.size(), parsed.size());
  WriteBytes(path, bytes.substr(0, 100));
  EXPECT_FALSE(Catalog::Load(options).loaded_from_cache());
  EXPECT_TRUE(Catalog::Load(options).loaded_from_cache());

  // Decoding with another key fails.
  std::vector<CatalogStar> stars;
  CatalogSummary summary;
  EXPECT_FALSE(DecodeCatalogCache(ReadBytes(path), "0000", &stars, &summary));
  EXPECT_TRUE(DecodeCatalogCache(ReadBytes(path), key, &stars, &summary));
}

// A star count whose product with the record size wraps around 2^64 to the bytes left passed
// the size check and allocated that many records (found while writing fuzz_catalog_cache): a
// cache of no star, one byte appended and the count set to 85^-1 mod 2^64 (records are 85
// bytes), its payload check recomputed, must be refused, not allocated.
TEST(CatalogCache, WrappingStarCountIsRefused) {
  CatalogSummary summary;
  summary.format = "hip2";
  const std::string valid = EncodeCatalogCache("k", {}, summary);
  std::vector<CatalogStar> stars;
  CatalogSummary decoded;
  ASSERT_TRUE(DecodeCatalogCache(valid, "k", &stars, &decoded));
  std::string bytes = valid.substr(0, valid.size() - 16);  // without the star count and the check
  uint64_t inverse = 85;  // Newton's iteration for 85^-1 mod 2^64 (each step doubles the bits)
  for (int k = 0; k < 6; ++k) inverse *= 2 - 85 * inverse;
  ASSERT_EQ(inverse * 85, 1u);
  bytes.append(reinterpret_cast<const char*>(&inverse), 8);
  bytes += 'x';  // the one byte "left" for the records
  const uint64_t check = std::stoull(Fnv1a64Hex(bytes), nullptr, 16);
  bytes.append(reinterpret_cast<const char*>(&check), 8);
  EXPECT_FALSE(DecodeCatalogCache(bytes, "k", &stars, &decoded));
  EXPECT_TRUE(stars.empty());
}

TEST(CatalogCache, ChangedSourceIsNotServedFromCacheAndUnwritableDirIsNoError) {
  if (!Exists(HipMainExtract())) GTEST_SKIP() << "no extract";
  const std::string dir = MakeTempDir();
  const std::string copy = dir + "/hip_main.dat.gz";
  WriteBytes(copy, ReadBytes(HipMainExtract()));
  CatalogOptions options;
  options.path = copy;
  options.cache_dir = dir + "/cache";
  Catalog::Load(options);
  ASSERT_TRUE(Catalog::Load(options).loaded_from_cache());
  // Rewrite the copy as the hip2 extract renamed: different content, must not hit the cache.
  if (Exists(Hip2Extract())) {
    WriteBytes(copy, ReadBytes(Hip2Extract()));
    const Catalog after = Catalog::Load(options);
    EXPECT_FALSE(after.loaded_from_cache());
    EXPECT_EQ(after.summary().format, "hip2");
  }
  // Cache folder under a regular file: cannot be created; loading still works.
  WriteBytes(dir + "/not_a_dir", "x");
  options.cache_dir = dir + "/not_a_dir/cache";
  const Catalog uncached = Catalog::Load(options);
  EXPECT_FALSE(uncached.loaded_from_cache());
  EXPECT_GT(uncached.size(), 0u);
}

TEST(CatalogCache, StellariumLoadTimesWithAndWithoutCache) {
  SKIP_WITHOUT_STELLARIUM();
  CatalogOptions options;
  options.cache_dir = MakeTempDir();
  const auto t0 = std::chrono::steady_clock::now();
  const Catalog parsed = Catalog::Load(options);
  const auto t1 = std::chrono::steady_clock::now();
  const Catalog cached = Catalog::Load(options);
  const auto t2 = std::chrono::steady_clock::now();
  ASSERT_TRUE(cached.loaded_from_cache());
  ASSERT_EQ(cached.size(), parsed.size());
  for (size_t i = 0; i < parsed.size(); ++i) ASSERT_TRUE(SameStar(parsed.star(i), cached.star(i)));
  const double parse_s = std::chrono::duration<double>(t1 - t0).count();
  const double cache_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf("Stellarium V<=9: %zu stars, parse %.3f s, cache %.3f s\n", parsed.size(), parse_s,
              cache_s);
  EXPECT_LT(cache_s, 1.0);
  EXPECT_LT(cache_s, parse_s);
}

}  // namespace
}  // namespace starcal::catalog
