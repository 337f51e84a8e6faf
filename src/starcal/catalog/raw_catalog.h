#pragma once
// What a catalogue reader returns before any selection: every usable record of the source
// files, plus bookkeeping for the description and the cache key.
#include <cstddef>
#include <string>
#include <vector>

#include "starcal/catalog/star.h"

namespace starcal::catalog {

// One file a catalogue was read from.
struct SourceFile {
  std::string path;      // as opened
  std::string checksum;  // "xxh3_64:<16 hex>" of the file's bytes (as stored, e.g. gzipped)
};

// All records of a catalogue source, unfiltered.
struct RawCatalog {
  std::string format;              // "stellarium", "hip_main" or "hip2"
  std::vector<CatalogStar> stars;  // every record with a position
  std::vector<SourceFile> files;   // files read, in reading order
  size_t records_read = 0;         // star records (binary) or star data lines (text) looked at
  size_t malformed_lines = 0;      // malformed text lines skipped (all files)
  std::string first_malformed;     // "path:line: problem" of the first one
  size_t no_astrometry = 0;        // records without Hipparcos astrometry (skipped)
  std::vector<std::string> notes;  // extra facts for the description (joins etc.)
};

// Marks as `multiple` every star whose non-zero id occurs in more than one record.
// Returns the number of records so marked.
size_t MarkRepeatedIdsAsMultiple(std::vector<CatalogStar>* stars);

}  // namespace starcal::catalog
