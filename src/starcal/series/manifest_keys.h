#pragma once
// The keys a series manifest may have (SPEC section 4, plus the keys starcal's own writers
// emit), and the check that every key of a manifest object is one of them.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace starcal::series {

// Where in a manifest an object sits; each has its own set of keys.
enum class ManifestObject { kTop, kCamera, kSite, kCatalog, kFrame, kPointingHint };

// The keys allowed in that object.
const std::vector<std::string>& AllowedManifestKeys(ManifestObject object);

// Checks that every key of `object` is allowed. An unknown key is an InputError(source,
// "<where><key>: unknown key (did you mean '<closest>'?)") unless `lenient`, when the same text
// is appended to `warnings` instead.
void CheckManifestKeys(const nlohmann::json& object, ManifestObject kind, const std::string& where,
                       const std::string& source, bool lenient, std::vector<std::string>* warnings);

}  // namespace starcal::series
