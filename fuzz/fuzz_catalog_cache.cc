// libFuzzer target for the catalogue cache file (catalog::DecodeCatalogCache, the binary cache
// Catalog::Load reuses instead of re-parsing the catalogue). Each input is decoded as it is and
// with its FNV-1a payload check recomputed (last 8 bytes), so the fuzzer reaches the records
// behind the check; the key is
// fuzz::kCatalogCacheKey, the seeds'. Decoded
// stars are indexed as Catalog::Load indexes them (Catalog::FromStars). A false return or a
// starcal::Error is the expected failure.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_support.h"
#include "starcal/catalog/catalog.h"
#include "starcal/catalog/catalog_cache.h"
#include "starcal/core/error.h"

namespace {

void Decode(const std::string& bytes) {
  using namespace starcal;
  std::vector<catalog::CatalogStar> stars;
  catalog::CatalogSummary summary;
  try {
    if (!catalog::DecodeCatalogCache(bytes, starcal::fuzz::kCatalogCacheKey, &stars, &summary)) return;
    catalog::Catalog::FromStars(std::move(stars), "fuzz.cache");
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  Decode(bytes);
  if (bytes.size() < 8) return 0;
  const uint64_t check = std::stoull(starcal::catalog::Fnv1a64Hex(bytes.substr(0, bytes.size() - 8)), nullptr, 16);
  std::memcpy(&bytes[bytes.size() - 8], &check, 8);
  Decode(bytes);
  return 0;
}
