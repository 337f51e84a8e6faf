// libFuzzer target for the pattern-database cache file (identify::PatternDatabase::Load; the
// databases `starcal catalog build` writes and identify reuses). Each input is loaded twice: as
// it is (magic, version and the XXH3 checksum at its end must hold), and with its checksum
// recomputed (the input minus its last 24 bytes, plus "xxh3_64:<hex>" of them), so that the
// fuzzer reaches the body parser behind the checksum. A database that loads is used as
// identification uses it: every pattern is looked up by its key and a cone is queried around
// its first star. Every failure must be a starcal::Error.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_support.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/identify/pattern_database.h"

namespace {

constexpr size_t kChecksumChars = 24;  // "xxh3_64:" + 16 hex, the file's last bytes

void LoadAndUse(const std::string& path) {
  using namespace starcal;
  try {
    const identify::PatternDatabase db = identify::PatternDatabase::Load(path);
    for (const identify::Pattern& p : db.patterns()) {
      bool found = false;
      db.ForEachWithKey(p.key, [&](const identify::Pattern& q) {
        found = found || &q == &p;
        return !found;
      });
      if (!found) std::abort();  // every stored pattern is reachable by its key
      db.sky_index().QueryCone(db.stars()[p.stars[0]].icrs_unit, 0.01);
    }
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  static const std::string path = fuzz::ScratchPath(".lisdb");
  if (!fuzz::WriteInput(path, data, size)) return 0;
  LoadAndUse(path);
  std::string body(reinterpret_cast<const char*>(data), size > kChecksumChars ? size - kChecksumChars : 0);
  body += BytesChecksum(body);
  if (!fuzz::WriteInput(path, reinterpret_cast<const uint8_t*>(body.data()), body.size())) return 0;
  LoadAndUse(path);
  return 0;
}
